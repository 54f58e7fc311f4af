"""Pictures people understand: on every shipped domain the side view holds the whole compound
(checked on the simulator's segmentation mask), ``--render`` writes it beside the top view, and
the HTML report validates (html5lib, strict) and references only images that exist; the chosen
plan is marked in the search graph."""

from __future__ import annotations

from dataclasses import replace
from html.parser import HTMLParser
from pathlib import Path

import html5lib
import networkx as nx
import pytest

from mogan_sym.planning.spec import load_spec
from mogan_sym.reporting.pictures import side_path
from mogan_sym.solve import solve

ROOT = Path(__file__).resolve().parents[1]
DOMAINS = sorted(p for p in (ROOT / "domains").glob("*.yaml") if p.name != "inventory.yaml")


class _Refs(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.refs: list[str] = []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "img":
            self.refs.append(a["src"])
        if tag == "a" and "href" in a:
            self.refs.append(a["href"])


@pytest.mark.parametrize("path", DOMAINS, ids=lambda p: p.stem)
def test_side_view_frames_the_compound_and_the_report_validates(path, tmp_path):
    task = load_spec(path)
    task = replace(task, budget=replace(task.budget, improve_seconds=min(task.budget.improve_seconds or 1.0, 1.0)))
    report = solve(task, render=tmp_path / "out.png", report_dir=tmp_path / "report")
    v = report.verifications[0]
    side = v.pictures.sides[-1]
    masks = side.masks()
    h, w = side.mask.shape
    assert masks.keys() <= set(v.state.names) and masks
    for j, name in enumerate(v.state.names):  # every placed object inside the frame, none touching its edge
        m = masks.get(name)
        if m is not None:
            assert not (m[0].any() or m[-1].any() or m[:, 0].any() or m[:, -1].any()), f"{name} touches the edge"
        b = v.state.boxes[j]  # hidden from the side (a ball in a cup): its box projects inside
        for x, z in ((b[0], b[2]), (b[3], b[5])):
            col, row = side.pixel(x, z, b[1])
            assert 0 < col < w and 0 < row < h, name
    assert (tmp_path / "out.png").is_file() and side_path(tmp_path / "out.png").is_file()
    page = tmp_path / "report" / "index.html"
    text = page.read_text()
    html5lib.HTMLParser(strict=True).parse(text)  # raises on any parse error
    refs = _Refs()
    refs.feed(text)
    assert refs.refs and all((page.parent / r).is_file() for r in refs.refs), refs.refs
    assert sum(r.startswith("step_") for r in refs.refs) == len(v.steps)
    assert set(map(Path, report.files)) >= {page, tmp_path / "out.png", side_path(tmp_path / "out.png")}


def test_the_chosen_plan_is_marked_in_the_graph(tmp_path):
    report = solve(load_spec(ROOT / "domains" / "tallest.yaml"), verify=False, graph=tmp_path / "g.graphml")
    g = nx.read_graphml(tmp_path / "g.graphml")
    chosen = [d for _, d in g.nodes(data=True) if d["chosen"]]
    assert len(chosen) == len(report.result.plan) + 1  # the root and one state per step
    assert max(chosen, key=lambda d: d["size"])["plan"] == " ".join(
        f"{s['object']}@{s['slot']}/{s['orientation']}" for s in report.result.plan)
    assert sum(d["chosen"] for _, _, d in g.edges(data=True)) == len(report.result.plan)
