"""Each goal type on hand-made cases with the simulator oracle (the true outcomes), and the
search's optimality against brute-force enumeration with both oracles."""

from __future__ import annotations

import pytest

from mogan_sym.oracles.sim import ParallelSimOracle, SimOracle
from mogan_sym.planning import predicates as pr
from mogan_sym.planning.oracle import Query
from mogan_sym.planning.search import RISK_EPS
from mogan_sym.planning.spec import task_from_dict
from mogan_sym.solve import make_oracle, plan
from mogan_sym.verify import execute
from tests.planning_helpers import brute_force, every_plan


def sim_solve(spec: dict):
    task = task_from_dict(spec, "case.yaml")
    oracle = SimOracle(task.inventory, task.objects, seed=task.seed)
    return task, oracle, plan(task, oracle)


def test_tallest_puts_the_ring_under_the_pole():
    _, _, r = sim_solve({"objects": ["pole", "ring_9"], "objective": {"maximize": "height"}})
    assert r.state.names == ("ring_9", "pole") and r.state.height == pytest.approx(0.19, abs=0.005)


def test_shortest_passes_the_ring_over_the_pole_which_then_encloses_it():
    _, _, r = sim_solve({"objects": ["pole", "ring_9"], "objective": {"minimize": "height"}})
    s = r.state
    assert s.names == ("pole", "ring_9") and s.height == pytest.approx(0.17, abs=0.005)
    assert pr.encloses(s, 1, 0) and not pr.inserted(s, 1, 0)


def test_occluded_drops_the_ball_into_the_cup():
    _, _, r = sim_solve({"objects": ["ball_1", "cup_10_5"], "objective": {"maximize": "occluded"}})
    s = r.state
    assert s.names == ("cup_10_5", "ball_1") and r.score == 1 and pr.inserted(s, 1, 0)


def test_a_cube_on_a_ball_topples_and_is_cut():
    _, _, r = sim_solve({"objects": ["ball_1", "cube"], "objective": {"maximize": "height"}})
    assert r.state.names == ("cube", "ball_1") and r.stats.cut_collapse >= 1
    ball_first = [d for _, d in r.graph.nodes(data=True) if d["plan"] == "ball_1@center/up cube@center/up"]
    assert ball_first and ball_first[0]["collapsed"]


def test_target_height_within_tolerance():
    _, _, r = sim_solve({"objects": ["pole", "ring_9"], "objective": {"target": "height", "value": 0.17,
                                                                       "tolerance": 0.005}})
    assert r.state.names == ("pole", "ring_9")


def test_bridge_in_simulation_and_its_verification():
    task, _, r = sim_solve({"mode": "nonlinear", "objects": ["cube_8_1", "cube_8_2", "cube"],
                            "constraints": [{"bridge": {}}]})
    s = r.state
    assert r.status == "optimal" and s.actions[-1].slot.name == "center"
    v = execute(task, s, seed=1000)
    assert v.success and pr.bridge_tops(v.state, ("left", "right"), "center", 0.01)
    assert v.state.boxes[-1, 2] > 0.07  # the top rests on the legs, not on the table


@pytest.mark.parametrize("objective", [{"maximize": "height"}, {"minimize": "height"},
                                       {"maximize": "distance", "between": ["ring_9", "cube"]}])
def test_sim_search_equals_brute_force(objective):
    task, oracle, r = sim_solve({"objects": ["cube", "ring_9", "cup_7_5"], "objective": objective})
    best, _ = brute_force(task, oracle)
    assert r.score == pytest.approx(best)


@pytest.mark.parametrize("objects,objective", [
    (["pole", "ring_12", "cup_7_5", "ball_1"], {"maximize": "height"}),
    (["cup_10_5", "cup_7_5", "cup_6_5", "ball_1"], {"maximize": "occluded"}),
    (["pole", "ring_10_5", "ring_9", "cube"], {"minimize": "height"}),
])
def test_learned_search_equals_brute_force(objects, objective):
    task = task_from_dict({"objects": objects, "objective": objective}, "case.yaml")
    oracle = make_oracle(task, "learned")
    r = plan(task, oracle)
    plans = every_plan(task, oracle)
    if not plans:
        assert r.status == "no-plan"
    else:  # the least risky plan within the objective's slack of the best
        best = max(sc for _, sc in plans)
        window = [s.risk for s, sc in plans if sc >= best - task.goal.objective.slack - 1e-9]
        # risks within RISK_EPS are ties (float32 noise between batch compositions)
        assert r.status == "optimal" and r.state.risk == pytest.approx(min(window), abs=RISK_EPS)
        assert r.score >= best - task.goal.objective.slack - 1e-9


def _untrained_oracle(tmp_path, e1: str):
    """A learned oracle over an untrained MOGAN of E1 mode ``e1`` (what it predicts is beside the
    point), with the shipped model's edges and actions, for a four-object tallest task."""
    import torch

    from mogan_sym.models.autoencoder import state_sha256
    from mogan_sym.models.checkpoint import load_autoencoder, load_model, save_model
    from mogan_sym.models.paths import AE_PATH
    from mogan_sym.models.registry import make_model
    from mogan_sym.oracles.learned import LearnedOracle
    from mogan_sym.oracles.observe import photograph

    task = task_from_dict({"objects": ["pole", "ring_12", "cup_6_5", "ball_1"], "objective": {"maximize": "height"}},
                          "case.yaml")
    _, meta = load_model(task.model)
    torch.manual_seed(0)
    net = make_model("mogan", 6, e1=e1).eval()
    save_model(tmp_path / f"{e1}.pt", net, edges=meta["edges"], actions=meta["actions"],
               ae_sha256=state_sha256(load_autoencoder(AE_PATH)), card={})
    frame = photograph(task.inventory, task.objects, seed=task.seed)
    oracle = LearnedOracle(tmp_path / f"{e1}.pt", task.inventory, task.objects, task.actions, frame, ensemble=False)
    s = task.root()
    for name in ("cup_6_5", "ring_12", "pole"):  # a three-object compound, grown through the oracle
        s = s.then(name, task.actions[0], oracle.predict([Query(s, name, task.actions[0])])[0], task.info.identity)
    return task, oracle, s


def _own_forward(oracle, s, q: Query, known=None):
    """E1 (m) of the oracle's model run on the query's graph directly."""
    import numpy as np
    import torch

    from mogan_sym.models.features import DM
    from mogan_sym.models.prefix import GraphBatch

    x = oracle.table[[oracle.obj[n] for n in s.names], [oracle.act[b] for b in s.actions]]
    new = oracle.table[[oracle.obj[q.name]], [oracle.act[q.action]]]
    g = GraphBatch(torch.from_numpy(x), torch.from_numpy(new), torch.from_numpy(oracle._state_edges(q)),
                   torch.zeros(s.size, dtype=torch.long), 1)
    with torch.no_grad():
        offsets = None if known is None else oracle.model.compound_offsets(g, known=known)
        return np.asarray(oracle.model(g, offsets=offsets).e1.numpy() / DM)


def test_learned_oracle_caches_prefix_rises_per_state_without_changing_a_prediction(tmp_path):
    import numpy as np

    task, oracle, s = _untrained_oracle(tmp_path, "rise")
    q = Query(s, "ball_1", task.actions[0])
    got = oracle.predict([q])[0]
    assert s.key in oracle._offset_cache  # computed once for the state, kept for its other children
    assert np.allclose(got.e1, _own_forward(oracle, s, q), atol=1e-6)  # the model's own forward, prefixes and all


def test_a_geo_model_plans_on_its_own_rollout_and_reads_what_the_camera_saw(tmp_path):
    import dataclasses

    import numpy as np
    import torch

    from mogan_sym.models.features import DM

    task, oracle, s = _untrained_oracle(tmp_path, "geo")
    q = Query(s, "ball_1", task.actions[0])
    rollouts, roll = [], oracle.model.compound_offsets
    oracle.model.compound_offsets = lambda *a, **k: rollouts.append(1) or roll(*a, **k)
    got = oracle.predict([q])[0]
    assert not rollouts  # s grew through the oracle: its parent's rollout, extended by the place predicted for it
    assert s.key in oracle._offset_cache  # the rollout once per state, kept for its other children
    assert np.allclose(got.e1, _own_forward(oracle, s, q), atol=1e-6)  # the model building the compound itself
    moved = s.boxes.copy()
    moved[1, [2, 5]] += 0.03  # the ring 3 cm higher than predicted
    oracle.forget()
    guessed = oracle.predict([dataclasses.replace(q, state=dataclasses.replace(s, boxes=moved))])[0]
    assert rollouts  # forgotten: rolled out again
    assert np.allclose(guessed.e1, got.e1, atol=1e-6)  # the planner's predicted boxes do not enter
    oracle.forget()
    seen_state = dataclasses.replace(s, boxes=moved, seen=(False, True, False))
    seen = oracle.predict([Query(seen_state, "ball_1", task.actions[0])])[0]
    assert np.abs(seen.e1 - got.e1).max() > 1e-4  # a box the camera saw does
    known = torch.full((3, 2), float("nan"))
    known[1] = torch.tensor(moved[1, [2, 5]] * DM, dtype=torch.float32)
    assert np.allclose(seen.e1, _own_forward(oracle, seen_state, q, known=known), atol=1e-6)


def test_the_simulator_oracle_reaches_an_unseen_state_by_replaying_its_path():
    task = task_from_dict({"objects": ["pole", "ring_9", "cup_10_5"], "objective": {"maximize": "height"}}, "t.yaml")
    a = task.actions[0]
    one, fresh = SimOracle(task.inventory, task.objects, seed=3), SimOracle(task.inventory, task.objects, seed=3)
    s = task.root()
    for name in ("cup_10_5", "ring_9"):
        s = s.then(name, a, one.predict([Query(s, name, a)])[0], task.info.identity)
    deep = fresh.predict([Query(s, "pole", a)])[0]  # fresh never saw the cup and ring placed
    assert fresh.placements == 3
    assert deep.box == pytest.approx(one.predict([Query(s, "pole", a)])[0].box, abs=0.002)


@pytest.mark.parametrize("objective", [{"maximize": "height"}, {"maximize": "occluded"}])
def test_the_parallel_simulator_oracle_finds_the_same_optimum(objective):
    task = task_from_dict({"objects": ["pole", "ring_12", "cup_10_5", "ball_1"], "objective": objective}, "t.yaml")
    single = plan(task, SimOracle(task.inventory, task.objects, seed=task.seed))
    par = ParallelSimOracle(task.inventory, task.objects, seed=task.seed, workers=2)
    try:
        both = plan(task, par)
    finally:
        par.close()
    assert both.status == single.status == "optimal"
    assert both.score == pytest.approx(single.score, abs=0.005)


def test_a_ball_in_a_cup_on_a_cup_is_in_the_upper_cup_not_on_the_lower():
    task = task_from_dict({"objects": ["cup_7_5", "cup_10_5", "ball_1"],
                           "constraints": [{"on": ["ball_1", "cup_7_5"]}, {"in": ["ball_1", "cup_10_5"]},
                                           {"on": ["cup_10_5", "cup_7_5"]}, {"in": ["ball_1", "cup_7_5"]}]},
                          "case.yaml")
    from mogan_sym.symbols.bilevel import replay

    oracle = SimOracle(task.inventory, task.objects, seed=task.seed)
    plan_ = replay(task, oracle, [(n, task.actions[0]) for n in ("cup_7_5", "cup_10_5", "ball_1")])[-1]
    v = execute(task, plan_, seed=1000)
    assert pr.resting_on(v.state, 2, 0)  # the ball's bottom lies within 1 cm of the lower cup's top...
    on, inside, cups, lower = v.constraints
    assert not on["holds"] and inside["holds"] and cups["holds"], v.constraints  # ... but it is in the upper cup
    assert not lower["holds"]
