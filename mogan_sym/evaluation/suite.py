"""What ``scripts/evaluate.py`` runs: prediction error, plan success, the bridge ablation, larger
sizes, and the one results report (results/REPORT.md with its plots)."""

from __future__ import annotations

import datetime
import json
import time
from pathlib import Path

from mogan_sym.models.paths import LEARNED
from mogan_sym.models.metrics import overall
from mogan_sym.evaluation.prediction import KEY_PAIRS, TestGraphs, score, worst_pairs
from mogan_sym.collection.testset import DEFAULT_TEST
from mogan_sym.evaluation.plan_report import bridge_text, plan_markdown, plot_plans, robust_text
from mogan_sym.evaluation.plan_runs import run_bridges, run_plans
from mogan_sym.evaluation.prediction_report import plot_tables, table_text

PANELS = {"linear": ("mogan", "mds"), "bridge": ("mogan", "mogaan", "moffan")}
FOLDER = {"linear": "linear", "bridge": "nonlinear"}
# the gate: MOGAN reached 51/54 = 94.4 % on this set (2026-12-15, 48/54 before the steered data); 0.88 leaves
# it three tasks of margin (47/54 = 87.0 % fails)
QUICK = {"sizes": [2, 3, 4], "configs": 3, "seed": 7, "bridges": 3, "threshold": 0.88}


def prediction_details(learned: Path = LEARNED, test: str | Path = DEFAULT_TEST) -> dict[str, dict[str, dict]]:
    """{panel: {model: score}} on the fixed test sets (:func:`mogan_sym.evaluation.prediction.score`)."""
    out: dict[str, dict[str, dict]] = {}
    for panel, models in PANELS.items():
        tg = TestGraphs(FOLDER[panel], test)  # the folder under learned/ is the mode
        out[panel] = {}
        for m in models:
            path = learned / FOLDER[panel] / m / "model.pt"
            s = score(path, tg)
            out[panel][s["name"]] = s
            if s["members"] > 1:  # what ships is the ensemble; its first member alone beside it
                out[panel][f"{s['name']}-single"] = score(path, tg, ensemble=False)
    return out


def prediction(learned: Path = LEARNED, test: str | Path = DEFAULT_TEST,
               details: dict | None = None) -> dict[str, dict]:
    """{panel: {model: {size: errors with floor_dm}}} on the fixed test sets."""
    details = details or prediction_details(learned, test)
    return {panel: {m: s["table"] for m, s in models.items()} for panel, models in details.items()}


def prediction_text(details: dict[str, dict[str, dict]]) -> str:
    """The prediction tables, the worst kind pairs and the error by depth, as printed text."""
    pred = prediction(details=details)
    out = [table_text("Linear towers, fixed test set: error by tower size (E1, E2 in dm; E3 = mean |p - label|)",
                      pred["linear"], paper=True), "",
           table_text("Bridge set (3 slots x 2 orientations), fixed test set: error by compound size",
                      pred["bridge"]), ""]
    for panel, models in details.items():
        for name, s in models.items():
            worst = ", ".join(f"{k} {v['e1_dm']:.3f} (n={v['n']})" for k, v in worst_pairs(s["pairs"]))
            key = ", ".join(f"{k} {s['pairs'][k]['e1_dm']:.3f}" for k in KEY_PAIRS if k in s["pairs"])
            depth = " ".join(f"{d}:{v['e1_dm']:.3f}" for d, v in s["depth"].items())
            brier = overall(s["table"])["brier"]
            like = " ".join(f"{k}:{v['e1_floor_set_dm']:.3f}/{v['floor_dm']:.3f}" for k, v in s["table"].items()
                            if v.get("e1_floor_set_dm") is not None)
            out += [f"{panel} {name}: E1 on the floor's own placements (those that stood under every repeat's "
                    f"noise) / the floor, by size: {like or '-'}",
                    f"{panel} {name}: worst below|placed pairs (E1 dm vs the object placed on): {worst}",
                    f"{panel} {name}: plan-deciding pairs: {key or '-'}",
                    f"{panel} {name}: E1 by depth below the top: {depth}; E3 Brier {brier:.3f}",
                    f"{panel} {name}: {calibration_text(s['calibration'])}"]
    return "\n".join(out)


def calibration_text(cal: dict) -> str:
    """One line: E3's expected calibration error with its reliability bins, and E1 interval coverage."""
    r = cal["e3"]
    bins = " ".join(f"[{b['lo']:.1f},{b['hi']:.1f}) n={b['n']} p={b['p_mean']:.2f} obs={b['rate']:.2f}"
                    for b in r["bins"] if b["n"])
    text = f"E3 ECE {r['ece']:.3f} (Brier {r['brier']:.3f}, n={r['n']}; bins: {bins})"
    if "e1_coverage" in cal:
        text += "; E1 interval coverage " + ", ".join(f"{lv}: {c:.3f}" for lv, c in cal["e1_coverage"].items())
    return text


def calibration_json(details: dict[str, dict[str, dict]]) -> dict:
    """{panel: {model: calibration}} for ``evaluate.py prediction --json``."""
    return {panel: {m: s["calibration"] for m, s in models.items()} for panel, models in details.items()}


def learning_curve_section(out_dir: Path) -> list[str]:
    """The learning curve's table (and plot) if ``scripts/learning_curve.py`` wrote one beside
    the report, else the command that makes it."""
    path = out_dir / "learning_curve.json"
    head = ["## Learning curve (MOGAN E1 in dm on the fixed test set by training-set size)", ""]
    if not path.exists():
        return head + ["Not run: `python scripts/learning_curve.py --data data/linear50k "
                       f"--out {out_dir / 'learning_curve'}`.", ""]
    rows = json.loads(path.read_text())
    sizes = sorted({int(k) for t in rows.values() for k in t})
    lines = ["| points | " + " | ".join(str(k) for k in sizes) + " |", "|---|" + "---|" * len(sizes)]
    for n, t in rows.items():
        cells = [t.get(str(k), {}).get("e1_dm") for k in sizes]
        lines.append(f"| {int(n):,} | " + " | ".join("-" if c is None else f"{c:.3f}" for c in cells) + " |")
    return head + lines + ["", "![learning curve](learning_curve.png)", ""]


def keyed(tables: dict[str, dict]) -> dict:
    """{panel: {model: {size: errors}}} with string sizes, for JSON."""
    return {p: {m: {str(k): v for k, v in t.items()} for m, t in tabs.items()} for p, tabs in tables.items()}


def success_rate(results: dict, model: str) -> float:
    cells = [c for per in results[model].values() for c in per.values()]
    return sum(c["success"] for c in cells) / max(sum(c["total"] for c in cells), 1)


def report(out_dir: Path, quick: bool = False, seed: int = 0, configs: int = 10, larger_configs: int = 3,
           workers: int = 2) -> dict:
    """Run everything and write ``out_dir/REPORT.md`` (+ plots, + report.json); returns the numbers."""
    out_dir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    doc = [f"# mogan_sym results ({datetime.date.today().isoformat()})", ""]
    numbers: dict = {}
    cmd = "python scripts/evaluate.py all" + (" --quick" if quick else "")
    doc += [f"Made by `{cmd}` on this machine; every plan judged in PyBullet.", ""]
    if quick:
        sizes, configs, seed = QUICK["sizes"], QUICK["configs"], QUICK["seed"]
    else:
        sizes = [2, 3, 4, 5]
        details = prediction_details()
        pred = prediction(details=details)
        numbers["prediction"] = keyed(pred)
        numbers["prediction_breakdown"] = {p: {m: {"pairs": s["pairs"], "depth": s["depth"]} for m, s in ms.items()}
                                           for p, ms in details.items()}
        plot_tables(out_dir / "prediction.png", pred)
        doc += ["## Prediction error on the fixed test sets (paper Table IV layout)", "", "```",
                prediction_text(details), "```", "", "![prediction error](prediction.png)", ""]
        doc += learning_curve_section(out_dir)
    plans = run_plans(["mogan", "mds", "random"], sizes, configs, seed, workers)
    numbers["plans"] = plans
    plot_plans(out_dir / "plans.png", plans["results"])
    rate = success_rate(plans["results"], "mogan")
    doc += ["## Plan success (paper Table III layout)", "",
            f"{configs} object sets per size from the linear set (seed {seed}), each enumerated in simulation "
            "and shared by its six tasks; success = executed under unseen placement noise, no collapse, and at "
            "least as good as the simulator's optimum less 1 cm (counts exactly; a target within 1 cm). "
            "`random` is a random order of the same objects, judged the same way. Paper: MOGAN 223/240 = "
            "92.9 %, MDS 160/240 = 66.7 %.", "", plan_markdown(plans["results"]), "",
            "Robustness: " + robust_text(plans["results"]).replace("\n", "; "), "",
            f"Time: enumeration {plans['seconds']['enumerate']} s, planning {plans['seconds']['plan']} s, "
            f"verification {plans['seconds']['verify']} s.", "", "![plan success](plans.png)", ""]
    bridges = run_bridges(["mogan", "mogaan", "moffan"], QUICK["bridges"] if quick else 10, seed, workers)
    numbers["bridge"] = bridges
    doc += ["## Bridge ablation (paper Table V layout)", "", "```", bridge_text(bridges["results"]), "```", ""]
    if not quick:
        larger = run_plans(["mogan"], [6, 7, 8], larger_configs, seed, workers, exhaustive=False)
        numbers["larger"] = larger
        doc += ["## Larger than the paper (sizes 6-8, MOGAN)", "",
                f"{larger_configs} sets per size; the optimum comes from the simulator oracle's branch-and-bound "
                "with a 12 s budget, and a task whose optimum it could not prove counts as unproven, never as a "
                "success. Search seconds per cell are in report.json.", "", plan_markdown(larger["results"]), ""]
    numbers["mogan_success"] = rate
    numbers["random_success"] = success_rate(plans["results"], "random")
    numbers["seconds"] = round(time.perf_counter() - t0, 1)
    doc += [f"Total wall time: {numbers['seconds']} s.", ""]
    (out_dir / "REPORT.md").write_text("\n".join(doc))
    (out_dir / "report.json").write_text(json.dumps(numbers, indent=1, default=str))
    return numbers
