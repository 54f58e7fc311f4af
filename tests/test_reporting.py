"""Pictures people understand: on every shipped domain the side view holds the whole compound
(checked on the simulator's segmentation mask), ``--render`` writes it beside the top view, and
the HTML report validates (html5lib, strict) and references only images that exist; the chosen
plan is marked in the search graph."""

from __future__ import annotations

from html.parser import HTMLParser
from pathlib import Path

import html5lib
import networkx as nx
import numpy as np
import pytest

from mogan_sym.outputs import side_path
from mogan_sym.planning.spec import load_spec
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
    report = solve(load_spec(path), render=tmp_path / "out.png", report_dir=tmp_path / "report")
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


def _executed(spec: dict, order: list[str]):
    """``order`` replayed by the simulator oracle as a plan, executed once in PyBullet with pictures."""
    from mogan_sym.oracles.sim import SimOracle
    from mogan_sym.planning.spec import task_from_dict
    from mogan_sym.symbols.bilevel import replay
    from mogan_sym.verify import execute

    task = task_from_dict(spec, "case.yaml")
    plan = replay(task, SimOracle(task.inventory, task.objects, seed=task.seed), [(n, task.actions[0]) for n in order])[-1]
    return plan, execute(task, plan, seed=1000, pictures=True)


def test_the_side_view_marks_a_collapse_and_what_was_never_placed():
    from mogan_sym.reporting.pictures import COLLAPSED, side_labels, side_view

    plan, v = _executed({"objects": ["ball_1", "cube", "ring_12"]}, ["ball_1", "cube", "ring_12"])
    assert v.state.collapsed and v.state.size == 2  # the cube topples off the ball; the ring is never placed
    side = v.pictures.sides[-1]
    labels = [text for text, *_ in side_labels(side, plan, v.state, plan.size)]
    assert labels[1].endswith(": collapsed") and labels[2] == "ring_12 (not placed)", labels
    framed = (np.asarray(side_view(side, plan, v.state)) == COLLAPSED).all(axis=2)
    assert framed[0].all() and framed[-1].all() and framed[:, 0].all()  # a red frame around the picture
    fine, w = _executed({"objects": ["cube", "ring_12"]}, ["cube", "ring_12"])
    assert not (np.asarray(side_view(w.pictures.sides[-1], fine, w.state)) == COLLAPSED).all(axis=2)[0].any()


def test_the_top_view_of_a_tall_tower_keeps_every_label_inside():
    from mogan_sym.reporting.pictures import top_labels, top_view

    order = ["cup_6_5", "cup_10_5", "ring_12", "pole", "ball_1"]  # 42 cm: its top leaves the camera's view
    _, v = _executed({"objects": order}, order)
    assert ("ball_1 (partly out of view)" in [t for t, _, _ in top_labels(v.pictures.top, v.state.names)])
    img = np.asarray(top_view(v.pictures.top, v.state.names))
    white = (img == 255).all(axis=2)  # label boxes are the only pure white in the picture
    assert white.any() and not (white[0].any() or white[-1].any() or white[:, 0].any() or white[:, -1].any())


def test_a_report_without_objective_says_so_and_shows_each_step_collapsed_or_not(tmp_path):
    from mogan_sym.planning.spec import task_from_dict
    from mogan_sym.solve import text

    task = task_from_dict({"objects": ["cube", "ring_12"], "constraints": [{"first": "cube"}]}, "safe.yaml")
    report = solve(task, report_dir=tmp_path / "report")
    page = (tmp_path / "report" / "index.html").read_text()
    assert "None" not in page and "<th>collapsed</th>" in page
    assert page.count('<span class="good">no</span>') == len(report.result.plan)  # no step collapsed
    out = text(report)
    assert "2 objects, 1 action;" in out
    report.verifications[0].steps[0].measured_bottom = -0.0002  # a box a hair under the table
    assert "-0.000" not in text(report) and " 0.000" in text(report)
