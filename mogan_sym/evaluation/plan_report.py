"""Tables, markdown and plots of the plan-success protocol and the bridge ablation."""

from __future__ import annotations

from pathlib import Path

from mogan_sym.evaluation.plan_protocol import PAPER, PAPER_BRIDGE, TASKS
from mogan_sym.evaluation.stats import ALPHA, unpaired_p, wilson


def _sum(cells: list[dict], key: str) -> int:
    return sum(int(c[key]) for c in cells)


def plan_rows(results: dict, paper: bool = True) -> list[list[str]]:
    """Rows: model, size, one 'success/total [no plan, failure]' cell per task, all, paper (``paper``
    False: left blank, where the paper's inventory figures would be read as the table's own)."""
    rows = []
    for model, per_task in results.items():
        sizes = sorted({int(k) for cells in per_task.values() for k in cells})
        for size in sizes + ["all"]:
            row = [model, str(size)]
            cells_all = []
            for t in TASKS:
                cells = [per_task[t][str(s)] for s in sizes] if size == "all" else [per_task[t].get(str(size))]
                cells = [c for c in cells if c]
                cells_all += cells
                if not cells:
                    row.append("-")
                    continue
                unp = sum(int(c.get("unproven", 0)) for c in cells)
                extra = f" ({unp} unproven; {_sum(cells, 'meets_best_found')} meet the best found)" if unp else ""
                nref = sum(int(c.get("no_reference", 0)) for c in cells)
                extra += f" ({nref} without reference)" if nref else ""
                row.append(f"{_sum(cells, 'success')}/{_sum(cells, 'total')} [{_sum(cells, 'no_plan')},"
                           f"{_sum(cells, 'failure')}]" + extra)
            s, n = _sum(cells_all, "success"), _sum(cells_all, "total")
            row.append(wilson(s, n).text())
            row.append(f"{sum(float(c['seconds']) for c in cells_all) / max(n, 1):.3f}")
            paper_row = PAPER.get(model, {}) if paper else {}
            if size == "all":
                ps = [v for k, vals in paper_row.items() if k in sizes for v in vals]
                row.append(f"{sum(ps)}/{10 * len(ps)}" if ps else "")
            else:
                row.append(f"{sum(paper_row[size])}/60" if size in paper_row else "")
            rows.append(row)
    return rows


HEAD = ["model", "size", *TASKS, "all", "search s/task", "paper"]


def plan_text(results: dict, title: str, paper: bool = True) -> str:
    rows = [HEAD] + plan_rows(results, paper)
    widths = [max(len(r[i]) for r in rows) for i in range(len(HEAD))]
    lines = [title, "cells: successes/tasks [no plan, failure]; all: successes/tasks = rate [Wilson 95 % interval]"]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]
    return "\n".join(lines)


def plan_markdown(results: dict, paper: bool = True) -> str:
    rows = plan_rows(results, paper)
    out = ["| " + " | ".join(HEAD) + " |", "|" + "---|" * len(HEAD)]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(out)


def paired_text(stats: dict) -> str:
    """The exact McNemar test of every pair of methods, one line each, significant ones marked."""
    lines = [f"paired tests on the same tasks (exact McNemar; * significant at {ALPHA:g}):"]
    for p in stats["mcnemar"]:
        mark = "*" if p["significant"] else " "
        lines.append(f" {mark} {p['a']} vs {p['b']}: {p['only_a']} only {p['a']}, {p['only_b']} only {p['b']} "
                     f"of {p['tasks']} tasks, p = {p['p_value']:.3g}")
    return "\n".join(lines)


def totals(results: dict, model: str, sizes: tuple[int, ...]) -> tuple[int, int]:
    """(successes, tasks) of ``model`` over every task at ``sizes``."""
    cells = [c for per in results[model].values() for k, c in per.items() if int(k) in sizes]
    return _sum(cells, "success"), _sum(cells, "total")


def beside_inventory(novel: dict, inventory: dict, sizes: tuple[int, ...]) -> list[dict]:
    """Per model of both tables: its success on the novel-object sets and on the inventory-only sets at
    ``sizes`` (Wilson intervals), the difference in points, and Fisher's exact test of the two rates (other
    sets: unpaired)."""
    out = []
    for m in novel:
        if m not in inventory:
            continue
        a, b = wilson(*totals(novel, m, sizes)), wilson(*totals(inventory, m, sizes))
        diff = None if not a.total or not b.total else round(100 * (a.rate - b.rate), 1)
        out.append({"model": m, "sizes": list(sizes), "novel": a.to_dict(), "inventory": b.to_dict(), "points": diff,
                    "p_value": round(unpaired_p(a.successes, a.total, b.successes, b.total), 4)})
    return out


def by_drawn(plans: list[dict]) -> dict[str, dict[str, dict[str, dict]]]:
    """Per model, the success of the tasks that count (those with a reference) whose set drew objects outside
    the inventory, by how many of its objects were drawn (``count``) and by each kind drawn (``kind``: a task
    counts under every kind its set drew), each with its Wilson interval: {model: {group: {key: interval}}}."""
    counts: dict[str, dict[str, dict[str, list[int]]]] = {}
    for p in plans:
        drawn = p.get("drawn") or {}
        if p["success"] is None or not drawn:
            continue
        m = counts.setdefault(p["model"], {"count": {}, "kind": {}})
        for group, key in [("count", str(len(drawn)))] + [("kind", k) for k in sorted(set(drawn.values()))]:
            cell = m[group].setdefault(key, [0, 0])
            cell[0] += bool(p["success"])
            cell[1] += 1
    return {m: {g: {k: wilson(*c).to_dict() for k, c in sorted(keys.items())} for g, keys in groups.items()}
            for m, groups in counts.items()}


def drawn_text(breakdown: dict) -> str:
    """:func:`by_drawn` as lines, one per model and group."""
    names = {"count": "by objects drawn outside the inventory in the set",
             "kind": "by the kind drawn (a set counts under each)"}
    lines = []
    for m, groups in breakdown.items():
        for g, keys in groups.items():
            cells = "; ".join(f"{k}: {wilson(c['successes'], c['total']).text()}" for k, c in keys.items())
            lines.append(f"{m} {names[g]}: {cells}")
    return "\n".join(lines)


def beside_markdown(rows: list[dict]) -> str:
    """The novel-object figures beside the inventory-only ones, one row per model."""
    out = ["| model | novel objects | inventory objects | difference (points) | p (Fisher, unpaired) |",
           "|---|---|---|---|---|"]
    for r in rows:
        a, b = (wilson(r[k]["successes"], r[k]["total"]) for k in ("novel", "inventory"))
        diff = "-" if r["points"] is None else f"{r['points']:+.1f}"
        out.append(f"| {r['model']} | {a.text()} | {b.text()} | {diff} | {r['p_value']:.3g} |")
    return "\n".join(out)


def robust_text(results: dict) -> str:
    """One-draw protocol: how many of the first model's successes hold under all five verification seeds."""
    lines = []
    for model, per_task in results.items():
        cells = [c for t in TASKS for c in per_task[t].values()]
        if not cells or "robust" not in cells[0]:
            continue
        planned = _sum(cells, "success") + _sum(cells, "failure")
        rob = _sum(cells, "robust")
        if rob or model == next(iter(results)):
            lines.append(f"{model}: {rob}/{planned} plans succeed under all 5 verification noise seeds")
    return "\n".join(lines)


def bridge_text(results: dict, stats: dict | None = None) -> str:
    """The bridge table: per model success, no plan, failure, total, its Wilson interval, the paper's row."""
    lines = ["model    success  no plan  failure  total   success rate [Wilson 95 %]      paper (success/no plan/failure)  search s"]
    for m, r in results.items():
        p = PAPER_BRIDGE.get(m)
        rate = wilson(int(r["success"]), int(r["total"])).text()
        lines.append(f"{m:<8} {r['success']:>7}  {r['no_plan']:>7}  {r['failure']:>7}  {r['total']:>5}   {rate:<31} "
                     f"{'/'.join(map(str, p)) if p else '':<33} {r['seconds']:.2f}")
    return "\n".join(lines)


def plot_plans(path: str | Path, results: dict) -> None:
    """Success rate per task (bars per model) and per size (lines per model)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 3.8))
    width = 0.8 / max(len(results), 1)
    for i, (model, per_task) in enumerate(results.items()):
        rates = []
        for t in TASKS:
            cells = list(per_task[t].values())
            rates.append(_sum(cells, "success") / max(_sum(cells, "total"), 1))
        a1.bar([j + i * width for j in range(len(TASKS))], rates, width, label=model)
        sizes = sorted({int(k) for cells in per_task.values() for k in cells})
        by_size = []
        for s in sizes:
            cells = [per_task[t][str(s)] for t in TASKS if str(s) in per_task[t]]
            by_size.append(_sum(cells, "success") / max(_sum(cells, "total"), 1))
        a2.plot(sizes, by_size, marker="o", label=model)
    a1.set_xticks([j + 0.4 - width / 2 for j in range(len(TASKS))], TASKS, fontsize=8)
    a1.set_ylabel("plan success (simulation)")
    a1.set_ylim(0, 1.05)
    a1.legend(fontsize=7)
    a2.set_xlabel("compound size")
    a2.set_ylim(0, 1.05)
    a2.legend(fontsize=7)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
