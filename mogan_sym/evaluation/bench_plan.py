"""Planning speed: the learned oracle inside the search, against exhaustive enumeration.

For each task (tallest, occluded) and compound size n, a few object sets are drawn from the
linear set and solved with the shipped model; per size we report search seconds
(``stats.seconds``), expanded states/s, oracle predictions/s inside the search (a prediction
= one child (state, action) evaluated, all its node queries included), and the children
evaluated as a share of exhaustive enumeration (every ordered prefix of every order:
sum_k n!/(n-k)! x actions^k, no cutting). Also: the bridge, and the whole ``solve.py`` command.
"""

from __future__ import annotations

import math
import random
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from mogan_sym.inventory import load_inventory
from mogan_sym.planning.oracle import Query
from mogan_sym.planning.spec import load_spec, task_from_dict
from mogan_sym.solve import make_oracle, plan

ROOT = Path(__file__).resolve().parents[2]


def exhaustive_children(n: int, actions: int) -> int:
    return sum(math.perm(n, k) * actions ** k for k in range(1, n + 1))


def bench_task(quantity: str, size: int, sets: int, seed: int) -> dict:
    inv = load_inventory()
    pool = [i.name for i in inv.instances(inv.mode("linear").set)]
    rng = random.Random(f"{quantity}-{size}-{seed}")
    rows: list[dict[str, Any]] = []
    for _ in range(sets):
        objects = rng.sample(pool, size)
        task = task_from_dict({"objects": objects, "objective": {"maximize": quantity}}, f"bench:{quantity}:{size}")
        r = plan(task, make_oracle(task, "learned"))
        st = r.stats
        rows.append({"objects": objects, "status": r.status, "seconds": st.seconds, "expanded": st.expanded,
                     "generated": st.generated, "oracle_seconds": st.oracle_seconds,
                     "share": st.generated / exhaustive_children(size, len(task.actions))})
    gen = sum(r["generated"] for r in rows)
    osec = sum(r["oracle_seconds"] for r in rows)
    sec = sum(r["seconds"] for r in rows)
    return {"size": size, "sets": sets, "seconds_mean": sec / sets, "seconds_max": max(r["seconds"] for r in rows),
            "expanded_per_s": sum(r["expanded"] for r in rows) / max(sec, 1e-9),
            "predictions_per_s": gen / max(osec, 1e-9), "generated_mean": gen / sets,
            "exhaustive": exhaustive_children(size, 1), "share_max": max(r["share"] for r in rows),
            "statuses": sorted({r["status"] for r in rows}), "runs": rows}


def oracle_throughput(batch: int = 256, rounds: int = 20) -> dict:
    """Raw predictions/s of the learned oracle on batches of size-6 compounds."""
    task = load_spec(ROOT / "domains" / "tallest.yaml")
    objects = list(task.objects)
    oracle = make_oracle(task, "learned")
    s = task.root()
    for name in objects[:4]:
        o = oracle.predict([Query(s, name, task.actions[0])])[0]
        s = s.then(name, task.actions[0], o, task.info.identity)
    qs = [Query(s, objects[4], task.actions[0])] * batch
    oracle.predict(qs)
    t = time.perf_counter()
    for _ in range(rounds):
        oracle.predict(qs)
    one = time.perf_counter()
    for _ in range(rounds * 4):
        oracle.predict(qs[:1])
    t1 = time.perf_counter() - one
    return {"batch": batch, "batched_per_s": batch * rounds / (one - t), "single_per_s": rounds * 4 / t1}


def bench_command(spec: str = "domains/tallest.yaml") -> float:
    t = time.perf_counter()
    subprocess.run([sys.executable, str(ROOT / "scripts" / "solve.py"), str(ROOT / spec)], check=True,
                   capture_output=True)
    return time.perf_counter() - t


def bench_plan(sizes: list[int], sets: int = 3, seed: int = 0, command: bool = True) -> dict:
    out: dict = {"tasks": {}}
    for quantity in ("height", "occluded"):
        name = "tallest" if quantity == "height" else "occluded"
        out["tasks"][name] = [bench_task(quantity, n, sets, seed) for n in sizes]
    bridge = load_spec(ROOT / "domains" / "bridge.yaml")
    r = plan(bridge, make_oracle(bridge, "learned"))
    out["bridge"] = {"status": r.status, "seconds": r.stats.seconds, "expanded": r.stats.expanded,
                     "generated": r.stats.generated}
    out["oracle"] = oracle_throughput()
    if command:
        out["solve_command_seconds"] = bench_command()
    return out


def restore_agreement(spec: str = "domains/tallest.yaml", samples: int = 40, seed: int = 0) -> dict:
    """How far a restored simulator state's outcome is from a freshly built and replayed scene's."""
    from mogan_sym.oracles.sim import SimOracle, noise_rng
    from mogan_sym.world.scene import Scene

    task = load_spec(ROOT / spec)
    rng = random.Random(seed)
    sim = SimOracle(task.inventory, task.objects, seed=task.seed)
    r = plan(task, sim)
    paths = [p for p in sim._known if p.count("@") >= 2]
    rng.shuffle(paths)
    diffs, e3_same = [], 0
    for p in paths[:samples]:
        steps = [s.split("@") for s in p.split(" ")]
        acts = {str(a): a for a in task.actions}
        with Scene(task.inventory, list(task.objects), seed=task.seed, park=False) as fresh:
            for i, (name, a) in enumerate(steps):
                prefix = " ".join("@".join(x) for x in steps[: i + 1])
                pl = fresh.place(name, acts[a], rng=noise_rng(task.seed, prefix))
        known = sim._known[p]
        diffs.append(float(np.abs(known.box - pl.after.states[-1].aabb).max()))
        e3_same += int(bool(known.p_collapse >= 0.5) == bool(pl.e3))
    n = len(diffs)
    return {"samples": n, "e3_agreement": e3_same / max(n, 1), "box_diff_max_m": max(diffs, default=0.0),
            "box_diff_median_m": float(np.median(diffs)) if diffs else 0.0, "search_status": r.status}

