"""One HTML page per solve (``scripts/solve.py SPEC --report DIR``): DIR/index.html with its images
as files beside it -- the spec, the plan, per step the side view with predicted and measured tops
and the step's risk, the verdicts, and the search graph's best branches with the chosen plan marked.
Executed by arm, each step's arm record (outcome, grasp, seconds) and an animation of the arm
building the compound (arm.gif)."""

from __future__ import annotations

import html
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import networkx as nx

from mogan_sym.reporting.film import write_gif
from mogan_sym.reporting.pictures import side_view, top_view
from mogan_sym.reporting.search_graph import draw_best_branches
from mogan_sym.reporting.text import number, plural

if TYPE_CHECKING:
    from mogan_sym.planning.search import SearchResult
    from mogan_sym.planning.spec import Task


class Report(Protocol):
    """What the page reads of a solve (:class:`mogan_sym.solve.Report` is one; this layer sits
    below the solve, so it names the fields instead of importing it)."""

    @property
    def task(self) -> Task: ...
    @property
    def result(self) -> SearchResult: ...
    @property
    def verifications(self) -> Sequence[Any]: ...  # mogan_sym.verify.Verification
    @property
    def against_sim(self) -> dict | None: ...
    def to_dict(self) -> dict: ...

STYLE = ("body{font-family:sans-serif;margin:2em;max-width:70em}table{border-collapse:collapse}"
         "td,th{border:1px solid #ccc;padding:4px 8px;text-align:left;vertical-align:top}"
         "pre{background:#f4f4f4;padding:1em}.bad{color:#b00}.good{color:#070}img{max-width:100%}")


def _verdict(v: bool | None) -> str:
    if v is None:
        return "<span>n/a</span>"
    return '<span class="good">yes</span>' if v else '<span class="bad">NO</span>'


def _row(*cells: str, head: bool = False) -> str:
    tag = "th" if head else "td"
    return "<tr>" + "".join(f"<{tag}>{c}</{tag}>" for c in cells) + "</tr>"


def write_report(report: Report, folder: str | Path) -> list[Path]:
    """Write ``folder``/index.html and its images; the paths written (index.html first)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    task, result, d = report.task, report.result, report.to_dict()
    e = html.escape
    written: list[Path] = []
    spec_path = Path(task.source)
    spec_text = spec_path.read_text() if spec_path.is_file() else str(task.raw)
    body = [f"<h1>{e(task.name)}</h1>", f"<p>spec <code>{e(task.source)}</code>, oracle <code>{e(d['oracle'])}</code>, "
            f"{plural(len(task.objects), 'object')}, {plural(len(task.actions), 'action')}, {d['seconds']} s</p>",
            f"<pre>{e(spec_text)}</pre>", "<h2>Goal</h2>", f"<p>{e(d['objective'])}</p>"]
    if d["constraints"]:
        body.append("<ul>" + "".join(f"<li>{e(c)}</li>" for c in d["constraints"]) + "</ul>")
    body.append("<h2>Verdict</h2>")
    if result.state is None:
        body.append(f'<p class="bad">no plan: {e(result.reason)}</p>')
    else:
        v = d["verified"]
        objective = task.goal.objective.quantity is not None
        rows = [_row("search", e(result.status))]
        if v is not None:
            rows.append(_row("executed by", e(v["execution"])))
        if objective:
            rows.append(_row("predicted value", e(str(d["predicted"]["value"]))))
        rows.append(_row("plan risk (predicted)", number(d["predicted"]["risk"])))
        if v is not None:
            rows += [_row("success", _verdict(v["success"])), _row("goal met", _verdict(v["goal_met"]))]
            if objective:
                rows += [_row("promise kept", _verdict(v["promise_kept"])),
                         _row("measured value", e(str(v["measured"]["value"])))]
            rows.append(_row("objects visible from the top", str(v["measured"]["visible"])))
            rows += [_row(f"constraint {e(c['constraint'])}",
                          _verdict(c["holds"]) + ("" if c["measured"] is None else
                                                  f" (measured {c['measured']:g}, predicted {c['predicted']:g})"))
                     for c in v["constraints"]]
            if v["violated"]:
                rows.append(_row("violated", e("; ".join(v["violated"]))))
        if report.against_sim is not None:
            a = report.against_sim
            rows.append(_row("optimal (simulator's own search)",
                             _verdict(a["optimal"]) + f" (optimum {a['optimum']}, gap {a['gap']})"))
        body.append("<table>" + "".join(rows) + "</table>")
        body += _steps(report, folder, written)
    graph_png = draw_best_branches(result.graph, folder / "search.png", title=f"{task.name}: best branches "
                                   f"({result.graph.number_of_nodes()} states searched; chosen plan in red)")
    nx.write_graphml(result.graph, str(folder / "search.graphml"))
    written += [graph_png, folder / "search.graphml"]
    body += ["<h2>Search</h2>", f"<p>{d['stats']['expanded']} states expanded, {d['stats']['generated']} children "
             f"evaluated, {d['stats']['seconds']} s; the whole graph: <a href=\"search.graphml\">search.graphml</a> "
             "(attribute <code>chosen</code> marks the plan)</p>", '<img src="search.png" alt="search graph">']
    page = folder / "index.html"
    page.write_text('<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
                    f"<title>mogan_sym: {e(task.name)}</title><style>{STYLE}</style></head><body>\n"
                    + "\n".join(body) + "\n</body></html>\n")
    return [page, *written]


def _steps(report: Report, folder: Path, written: list[Path]) -> list[str]:
    """The plan table, with a side view after each step when the verification took pictures."""
    plan = report.result.state
    assert plan is not None  # the table is of a plan
    ver = report.verifications[0] if report.verifications else None
    pics = ver.pictures if ver is not None else None
    by_arm = ver is not None and any(st.arm is not None for st in ver.steps)
    head = _row("step", "object", "action", "predicted top (m)", "measured top (m)", "p(collapse)", "collapsed",
                *(["by arm"] if by_arm else []), "side view", head=True)
    rows = []
    for j, (name, action) in enumerate(zip(plan.names, plan.actions)):
        executed = ver.steps[j] if ver is not None and j < len(ver.steps) else None
        measured = (number(executed.measured_top) if executed is not None
                    else ("not placed" if ver is not None else "not verified"))
        collapsed = "" if executed is None else ('<span class="bad">yes</span>' if executed.collapsed
                                             else '<span class="good">no</span>')
        img = ""
        if pics is not None and ver is not None and j < len(pics.sides):
            p = folder / f"step_{j + 1}.png"
            side_view(pics.sides[j], plan, ver.state, upto=j + 1).save(p)
            written.append(p)
            img = f'<img src="{p.name}" alt="side view after step {j + 1}" width="420">'
        arm = [_arm_cell(executed.arm if executed is not None else None)] if by_arm else []
        rows.append(_row(str(j + 1), html.escape(name), html.escape(str(action)), number(plan.boxes[j, 5]), measured,
                         number(plan.p_steps[j], 2), collapsed, *arm, img))
    out = ["<h2>Plan</h2>", "<table>" + head + "".join(rows) + "</table>"]
    if ver is not None and getattr(ver, "film", None):
        p = write_gif(folder / "arm.gif", ver.film)
        written.append(p)
        out += ["<h2>The arm at work</h2>", f"<p>noise seed {ver.seed}: the arm picks each object from the table "
                f"and releases it over the compound ({len(ver.film)} frames)</p>",
                f'<img src="{p.name}" alt="the arm building the compound">']
    if pics is not None and ver is not None:
        p = folder / "top.png"
        top_view(pics.top, ver.state.names).save(p)
        written.append(p)
        out += ["<h2>The top camera at the end</h2>", f'<img src="{p.name}" alt="top view">']
    return out


def _arm_cell(rec: dict | None) -> str:
    """A step's arm record: its outcome (and the phase a failure stopped in), the grasp, the seconds."""
    if rec is None:
        return ""
    ok = rec["outcome"] == "placed"
    outcome = (f'<span class="good">{html.escape(rec["outcome"])}</span>' if ok else
               f'<span class="bad">{html.escape(rec["outcome"])}</span> (in {html.escape(rec["phase"])})')
    g = rec["grasp"]
    grasp = (f"grasp at yaw {g['yaw_deg']:g}&deg;, {100 * g['opening']:.1f} cm open"
             + (", attached" if rec.get("attach") else "") if "yaw_deg" in g else "")
    return (f"{outcome}<br>{grasp}<br>IK {rec['ik_seconds']:.3f} s, paths {rec['path_seconds']:.3f} s, "
            f"{rec['seconds']:.2f} s in all")
