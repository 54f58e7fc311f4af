"""What ``scripts/evaluate.py`` runs: prediction error, plan success, the bridge ablation, larger
sizes, and the one results report (docs/results.md with its plots)."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import subprocess
import time
from pathlib import Path
from typing import TypedDict

from mogan_sym.collection.testset import DEFAULT_TEST
from mogan_sym.evaluation.bootstrap import e1_difference
from mogan_sym.evaluation.bridge_runs import BridgeRun, run_bridges
from mogan_sym.evaluation.cache import cached
from mogan_sym.evaluation.draws import DRAWS, majority
from mogan_sym.evaluation.plan_report import (
    beside_inventory,
    beside_markdown,
    bridge_text,
    by_drawn,
    drawn_text,
    paired_text,
    plan_markdown,
    plot_plans,
    robust_text,
)
from mogan_sym.evaluation.plan_runs import ONE_DRAW, OPTIMUM, ROBUST, PlanRun, pooled, run_plans
from mogan_sym.evaluation.prediction import KEY_PAIRS, TestGraphs, score, worst_pairs
from mogan_sym.evaluation.prediction_report import plot_tables, table_text
from mogan_sym.evaluation.tiers import BRIDGE_SETS, TIERS
from mogan_sym.models.checkpoint import load_autoencoder
from mogan_sym.models.metrics import overall
from mogan_sym.models.paths import LEARNED

PANELS = {"linear": ("mogan", "mds"), "bridge": ("mogan", "mogaan", "moffan")}
FOLDER = {"linear": "linear", "bridge": "nonlinear"}


class Quick(TypedDict):
    sizes: list[int]
    configs: int
    seed: int
    bridges: int
    draws: int
    threshold: float  # CI fails below this MOGAN plan success


# CI's gate: the robust protocol with 4 draws on 54 tasks (53 with a reference). MOGAN measures 48/53 = 90.6 %
# there (random orders 62.3 %); the threshold is that less two tasks (46/53 = 86.8 %). One bridge per bridge model
# checks the ablation's path end to end (a bridge search is minutes of CPU; the gate does not judge its success).
QUICK: Quick = {"sizes": [2, 3, 4], "configs": 3, "seed": 7, "bridges": 1, "draws": 4, "threshold": 0.86}


def prediction_details(learned: Path = LEARNED, test: str | Path = DEFAULT_TEST,
                       missing_ok: bool = False) -> dict[str, dict[str, dict]]:
    """{panel: {model: score}} on the fixed test sets (:func:`mogan_sym.evaluation.prediction.score`); with
    ``missing_ok``, a model ``learned`` lacks is left out (an earlier version's folder)."""
    out: dict[str, dict[str, dict]] = {}
    ae = load_autoencoder(learned / "autoencoder" / "model.pt")  # the features those models were trained on
    for panel, models in PANELS.items():
        tg = TestGraphs(FOLDER[panel], test, ae)  # the folder under learned/ is the mode
        out[panel] = {}
        for m in models:
            path = learned / FOLDER[panel] / m / "model.pt"
            if missing_ok and not path.exists():
                continue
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
            ci = " ".join(f"{k}:[{v['e1_ci_dm'][0]:.3f},{v['e1_ci_dm'][1]:.3f}]" for k, v in s["table"].items()
                          if v.get("e1_ci_dm"))
            like = " ".join(f"{k}:{v['e1_floor_set_dm']:.3f}/{v['floor_dm']:.3f}" for k, v in s["table"].items()
                            if v.get("e1_floor_set_dm") is not None)
            out += [f"{panel} {name}: E1 on the floor's own placements (those that stood under every repeat's "
                    f"noise) / the floor, by size: {like or '-'}",
                    f"{panel} {name}: worst below|placed pairs (E1 dm vs the object placed on): {worst}",
                    f"{panel} {name}: plan-deciding pairs: {key or '-'}",
                    f"{panel} {name}: E1 95 % interval by size (placements resampled): {ci}",
                    f"{panel} {name}: E1 by depth below the top: {depth}; E3 Brier {brier:.3f}",
                    f"{panel} {name}: {calibration_text(s['calibration'])}"]
    return "\n".join(out)


def against(details: dict[str, dict[str, dict]], old: dict[str, dict[str, dict]]) -> dict:
    """{panel: {model: {size: {e1_dm, old_e1_dm, old_e1_ci_dm, diff_dm, lo, hi, worse, better, above}}}}: each
    model scored in both ``details`` and ``old`` (another learned/ folder on the same test set): its E1 beside the
    old one's and its 95 % interval, and the paired difference (now - before) with its 95 % interval. ``worse``
    / ``better``: that interval lies above / below 0 (the test that sees a change, both models scored on the same
    placements); ``above``: the E1 lies above the old model's own interval (a coarser test, which needs a change
    larger than the test set's sampling)."""
    out: dict[str, dict] = {}
    for panel, models in details.items():
        for name, s in models.items():
            if name not in old.get(panel, {}):
                continue
            was = old[panel][name]
            rows = {}
            for k, d in e1_difference(s["errors"], was["errors"]).items():
                ci = was["table"][k].get("e1_ci_dm")
                e1 = s["table"][k]["e1_dm"]
                rows[k] = {"e1_dm": e1, "old_e1_dm": was["table"][k]["e1_dm"], "old_e1_ci_dm": ci, **d,
                           "worse": d["lo"] is not None and d["lo"] > 0,
                           "better": d["hi"] is not None and d["hi"] < 0,
                           "above": ci is not None and e1 > ci[1]}
            out.setdefault(panel, {})[name] = rows
    return out


def _sizes(rows: dict, key: str) -> str:
    ks = [str(k) for k, r in rows.items() if r[key]]
    return f"size{'s' if len(ks) > 1 else ''} {', '.join(ks)}" if ks else "none"


def against_text(rows: dict, old: Path) -> str:
    """:func:`against` as printed lines, one per model."""
    out = [f"Against {old}: E1 now / before [before's 95 % interval], the paired difference now - before [its 95 %",
           "interval]; + worse, - better (the paired interval excludes 0), * now above before's interval"]
    for panel, models in rows.items():
        for name, t in models.items():
            cells = []
            for k, r in t.items():
                ci, mark = r["old_e1_ci_dm"], ("+" if r["worse"] else "-" if r["better"] else "")
                cells.append(f"{k}: {r['e1_dm']:.3f} / {r['old_e1_dm']:.3f}"
                             + (f" [{ci[0]:.3f},{ci[1]:.3f}]" if ci else "") + f" {r['diff_dm']:+.3f}"
                             + (f" [{r['lo']:+.3f},{r['hi']:+.3f}]" if r["lo"] is not None else "")
                             + mark + ("*" if r["above"] else ""))
            out.append(f"{panel} {name}: " + "; ".join(cells) + f" -- worse at {_sizes(t, 'worse')}, better at "
                       f"{_sizes(t, 'better')}, above before's interval at {_sizes(t, 'above')}")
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


def _plan_section(title: str, r: dict, about: str, plot: Path | None, paper: bool = True) -> list[str]:
    lines = [f"## {title}", "", about, "", plan_markdown(r["results"], paper), "", "```", paired_text(r["stats"]), "```",
             ""]
    if r["protocol"] == ONE_DRAW:
        lines += ["Robustness: " + robust_text(r["results"]).replace("\n", "; "), ""]
    s = r["seconds"]
    lines += [f"Time: sets {s['sets']} s, enumeration {s['enumerate']} s, planning {s['plan']} s, execution "
              f"{s['verify']} s.", ""]
    if plot is not None:
        plot_plans(plot, r["results"])
        lines += [f"![{title}]({plot.name})", ""]
    return lines


ROBUST_ABOUT = ("Robust protocol: every order of a set executed under the same {n} fresh-scene noise draws as the "
                "plans; a plan succeeds when it meets the goal in at least {k} of them and its median is within 1 cm "
                "(counts: exactly) of the best such median; tasks no order meets in {k} draws have no reference and "
                "are counted apart. Cells: successes/tasks [no plan, failure]; the total with its Wilson 95 % "
                "interval. `optimum` is the one-draw enumeration's best order (perfect physics, other draws); "
                "`random` a random order of the same objects.")
ONE_DRAW_ABOUT = ("One-draw protocol (the paper's table): each set enumerated by the simulator oracle under three "
                  "noise draws; a plan succeeds when, executed under one unseen noise seed, nothing collapses and "
                  "its value is at least the best three-draw median less 1 cm (counts exactly; a target within 1 cm). "
                  "Paper: MOGAN 223/240 = 92.9 %, MDS 160/240 = 66.7 %.")


CLOSED_ABOUT = ("The same tasks and draws, each plan executed one placement at a time: after every placement the "
                "depth camera looks and the planner re-plans the rest from what it sees (MOGAN), or the simulator "
                "oracle re-plans from the executed scene (sim). Judged as above, against the first plan's promise.")


# what decides a run's figures: the code, the shipped models and the inventory (not the docs, tests or scripts)
DECIDING = ("mogan_sym", "learned", "domains", "pyproject.toml")


def _code_digest(root: Path | None = None) -> str | None:
    """A digest of the tracked files that decide the figures (:data:`DECIDING`) when none of them has
    changes (else None: nothing is kept). A commit that changes only the docs keeps the runs."""
    root = Path(__file__).resolve().parents[2] if root is None else root
    try:
        files = subprocess.run(["git", "ls-files", "-s", "--", *DECIDING], cwd=root, capture_output=True,
                               text=True, check=True)
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", *DECIDING], cwd=root,
                               capture_output=True, text=True, check=True)
    except (OSError, subprocess.CalledProcessError):
        return None
    if dirty.stdout.strip() or not files.stdout.strip():
        return None
    return hashlib.sha256(files.stdout.encode()).hexdigest()


def _kept(cache: Path | None, run: PlanRun | BridgeRun) -> dict:
    """``run``'s results, kept beside the enumerations (``cache``'s sibling folder ``runs``) under the
    run's settings and the digest of the code and models (:func:`_code_digest`): an ``evaluate.py all``
    stopped half-way resumes with the runs it finished. Nothing is kept from code with uncommitted changes."""
    commit = _code_digest() if cache is not None else None
    fields = {k: v for k, v in dataclasses.asdict(run).items() if k not in ("workers", "cache")}
    compute = (lambda: run_plans(run)) if isinstance(run, PlanRun) else (lambda: run_bridges(run))
    if commit is None or cache is None:  # (no cache: no commit asked for)
        return compute()
    return cached(Path(cache).parent / "runs", type(run).__name__, [commit, json.loads(json.dumps(fields, default=str))],
                  compute)


NOVEL_BESIDE = ("Beside the paper tier's figures at the same sizes (its inventory-only sets above, same seeds and "
                "protocol): the difference in points, and Fisher's exact test of the two rates (other sets, so "
                "unpaired).")


def _novel_section(numbers: dict, paper_robust: dict, rows: tuple[str, ...], seeds: tuple[int, ...],
                   cache: Path | None, workers: int, draws: int, out_dir: Path) -> list[str]:
    """The novel-object tier under the robust protocol (seeds pooled), beside the paper tier at its sizes."""
    novel = TIERS["novel"]
    per_seed = [_kept(cache, PlanRun(rows, novel.sizes, novel.configs, sd, protocol=ROBUST, draws=draws,
                                     workers=workers, cache=cache, novel_share=novel.novel_share)) for sd in seeds]
    r = per_seed[0] if len(per_seed) == 1 else pooled(per_seed)
    numbers["novel"] = r
    numbers["novel_vs_inventory"] = beside = beside_inventory(r["results"], paper_robust["results"], novel.sizes)
    sizes = f"{min(novel.sizes)}-{max(novel.sizes)}"
    title = f"Novel objects, sizes {sizes} (robust protocol, {draws} draws; seeds {', '.join(map(str, seeds))} pooled)"
    lines = _plan_section(title, r, novel.about[0].upper() + novel.about[1:] + ".", out_dir / "plans_novel.png",
                          paper=False)
    drawn = by_drawn(r["plans"])
    numbers["novel_by_drawn"] = drawn
    return lines + [NOVEL_BESIDE, "", beside_markdown(beside), "", "```", drawn_text(drawn), "```", ""]


def report(out_dir: Path, quick: bool = False, seeds: tuple[int, ...] = (11, 12), cache: Path | None = None,
           workers: int = 2, draws: int = DRAWS) -> dict:
    """Run every table into ``out_dir/results.md`` (+ plots, + results.json); returns the numbers.

    The paper tier runs under both protocols at every seed of ``seeds`` (pooled, tasks paired within
    each seed); the larger sets and the bridges at the first seed; the closed loop and the novel-object tier
    (beside the paper tier at its sizes) under the robust protocol at every seed. ``quick``: CI's gate, the robust
    protocol with 4 draws on 54 tasks and one bridge (:data:`QUICK`)."""
    out_dir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    cmd = "python scripts/evaluate.py all" + (" --quick" if quick else f" --seed {','.join(map(str, seeds))}")
    doc = ["# mogan_sym results", "", f"Generated by `{cmd}`; every plan is judged in PyBullet.", ""]
    numbers: dict = {}
    if quick:
        q = QUICK
        r = run_plans(PlanRun(("mogan", "mds", "random"), tuple(q["sizes"]), q["configs"], q["seed"],
                              protocol=ROBUST, draws=q["draws"], workers=workers, cache=cache))
        numbers["plans"] = r
        doc += _plan_section(f"Plan success, quick set (robust protocol, {q['draws']} draws, seed {q['seed']})", r,
                             ROBUST_ABOUT.format(n=q["draws"], k=majority(q["draws"])), out_dir / "plans.png")
        b = run_bridges(BridgeRun(("mogan", "mogaan", "moffan"), q["bridges"], q["seed"], protocol=ROBUST,
                                  draws=q["draws"], workers=workers))
        numbers["bridge"] = b
        doc += ["## Bridges, quick set", "", "```", bridge_text(b["results"]), "```", ""]
        rate_of = r["results"]
    else:
        path = out_dir / "results.md"
        stages = ["prediction", "paper tier (robust)", "paper tier (one draw)", "sizes 6-8", "bridges",
                  "closed loop", "novel objects"]

        def done(stage: str) -> None:
            """Write the report so far: a stopped run leaves every finished table (and resumes from them)."""
            stages.remove(stage)
            path.write_text("\n".join(doc + ["## Not run yet", "", "This report is written after each stage; "
                                                "`evaluate.py all` resumes from the runs it kept. Still to run: "
                                                + ", ".join(stages) + ".", ""]))

        if Path(DEFAULT_TEST).exists():
            details = prediction_details()
            pred = prediction(details=details)
            numbers["prediction"] = keyed(pred)
            plot_tables(out_dir / "prediction.png", pred)
            doc += ["## Prediction error on the fixed test sets (paper Table IV layout)", "", "```",
                    prediction_text(details), "```", "", "![prediction error](prediction.png)", ""]
        else:
            doc += ["## Prediction error on the fixed test sets", "",
                    f"Not run: no fixed test sets in {DEFAULT_TEST} (`python scripts/collect_testset.py`).", ""]
        done("prediction")
        paper = TIERS["paper"]
        rows = ("mogan", "mds", "random", OPTIMUM, "sim")
        seed_text = ", ".join(map(str, seeds))
        by_protocol = {}
        for protocol, stage in ((ROBUST, "paper tier (robust)"), (ONE_DRAW, "paper tier (one draw)")):
            per_seed = [_kept(cache, PlanRun(rows, paper.sizes, paper.configs, sd, protocol=protocol, draws=draws,
                                             workers=workers, cache=cache)) for sd in seeds]
            by_protocol[protocol] = per_seed[0] if len(per_seed) == 1 else pooled(per_seed)
            if protocol == ROBUST:
                doc += _plan_section(f"Plan success, sizes 2-5 (robust protocol, {draws} draws; seeds {seed_text} "
                                     "pooled)", by_protocol[ROBUST], ROBUST_ABOUT.format(n=draws, k=majority(draws)),
                                     out_dir / "plans_robust.png")
            else:
                doc += _plan_section(f"Plan success, sizes 2-5 (one-draw protocol; seeds {seed_text} pooled)",
                                     by_protocol[ONE_DRAW], ONE_DRAW_ABOUT, out_dir / "plans_one_draw.png")
            numbers["plans"] = by_protocol
            done(stage)
        large = TIERS["large"]
        big = _kept(cache, PlanRun(("mogan", "mds", "random", "sim"), large.sizes, large.configs, seeds[0],
                                   protocol=ROBUST, draws=draws, exhaustive=False, workers=workers, cache=cache))
        numbers["large"] = big
        doc += _plan_section(f"Plan success, sizes 6-8 (robust protocol, {draws} draws, seed {seeds[0]})", big,
                             large.about[0].upper() + large.about[1:] + ".", out_dir / "plans_large.png")
        done("sizes 6-8")
        bridge_rows = ("mogan", "mogaan", "moffan", "random", "sim")
        b = _kept(cache, BridgeRun(bridge_rows, BRIDGE_SETS[ROBUST], seeds[0], protocol=ROBUST, draws=draws,
                                   workers=workers))
        b1 = _kept(cache, BridgeRun(bridge_rows[:3], BRIDGE_SETS[ONE_DRAW], seeds[0], protocol=ONE_DRAW,
                                    workers=workers))
        numbers["bridge"] = {ROBUST: b, ONE_DRAW: b1}
        doc += [f"## Bridges (paper Table V layout), seed {seeds[0]}", "",
                f"Robust protocol, {BRIDGE_SETS[ROBUST]} tasks, {draws} draws: a success when all six objects are "
                f"placed, nothing collapses and the bridge holds in at least {majority(draws)} draws.", "", "```",
                bridge_text(b["results"]), paired_text(b["stats"]), "```", "",
                f"One-draw protocol, the paper's {BRIDGE_SETS[ONE_DRAW]} tasks:", "", "```",
                bridge_text(b1["results"]), "```", ""]
        done("bridges")
        closed = [_kept(cache, PlanRun(("mogan", "sim"), paper.sizes, paper.configs, sd, protocol=ROBUST, draws=draws,
                                       closed_loop=True, workers=workers, cache=cache)) for sd in seeds]
        numbers["closed_loop"] = closed[0] if len(closed) == 1 else pooled(closed)
        doc += _plan_section(f"Closed loop, sizes 2-5 (robust protocol, {draws} draws; seeds {seed_text} pooled)",
                             numbers["closed_loop"], CLOSED_ABOUT, out_dir / "plans_closed_loop.png")
        done("closed loop")
        doc += _novel_section(numbers, by_protocol[ROBUST], rows, seeds, cache, workers, draws, out_dir)
        rate_of = by_protocol[ROBUST]["results"]
    numbers["mogan_success"] = success_rate(rate_of, "mogan")
    numbers["random_success"] = success_rate(rate_of, "random")
    numbers["seconds"] = round(time.perf_counter() - t0, 1)
    doc += [f"Total wall time: {numbers['seconds']:.0f} s on this machine.", ""]
    path = out_dir / "results.md"
    path.write_text("\n".join(doc))
    (out_dir / "results.json").write_text(json.dumps(numbers, indent=1, default=str))
    numbers["path"] = str(path)
    return numbers
