"""The plan-space hill climb (planning/improve.py) on the hand-made rule oracle."""

from __future__ import annotations

import itertools

import pytest

from mogan_sym.planning.improve import Replayer, improve, neighbours
from mogan_sym.planning.oracle import Query
from mogan_sym.planning.spec import task_from_dict
from tests.planning_helpers import RiskyRuleOracle, brute_force
from tests.test_planning import rule_oracle


def _task(objects, **spec):
    return task_from_dict({"objects": objects, "objective": {"maximize": "height"}, **spec}, "test.yaml")


def _replay(task, oracle, names):
    s = task.root()
    for n in names:
        s = s.then(n, task.actions[0], oracle.predict([Query(s, n, task.actions[0])])[0], task.info.identity)
    return s


def test_the_neighbours_are_every_plan_one_change_away_once():
    task = _task(["cube", "ring_9", "pole"])
    kinds, a = task.info.identity, task.actions[0]
    steps = tuple((n, a) for n in ("cube", "ring_9", "pole"))
    got = [tuple(n for n, _ in c) for c in neighbours(steps, [], task.actions, kinds, use_all=True)]
    # with three objects every other order is one swap or one move away, and none comes twice
    order = ("cube", "ring_9", "pole")
    assert sorted(got) == sorted(p for p in itertools.permutations(order) if p != order)
    twins = _task(["ball_1", "ball_2", "cup_10_5"])
    steps = tuple((n, a) for n in ("cup_10_5", "ball_1", "ball_2"))
    got = [tuple(n for n, _ in c) for c in neighbours(steps, [], twins.actions, twins.info.identity, use_all=True)]
    assert ("cup_10_5", "ball_2", "ball_1") not in got  # identical objects swapped: the same plan
    assert len(got) == len({tuple(twins.info.identity[n] for n in c) for c in got}) == 2
    # with use_all: false also one object fewer, or one of those left out more (at every position)
    part = list(neighbours(steps[:2], ["ball_2"], twins.actions, twins.info.identity, use_all=False))
    names = {tuple(n for n, _ in c) for c in part}
    assert {("cup_10_5",), ("ball_1",), ("ball_2", "cup_10_5", "ball_1"), ("cup_10_5", "ball_2", "ball_1")} <= names
    assert ("cup_10_5", "ball_1", "ball_2") not in names  # = the line above, up to identical objects
    one = {tuple(n for n, _ in c) for c in neighbours(steps[:1], ["ball_1", "ball_2"], twins.actions,
                                                       twins.info.identity, use_all=False)}
    assert len(one & {("ball_1",), ("ball_2",)}) == 1  # the cup exchanged for a ball (one of the two, identical)


def test_replays_share_their_prefixes_and_stop_where_a_prefix_is_cut():
    task = _task(["cube", "ring_9", "pole", "ball_1"])
    oracle = rule_oracle(task)
    a = task.actions[0]
    r = Replayer(task.root(), task.goal, oracle, task.info.identity)
    plans = [tuple((n, a) for n in order) for order in
             (("cube", "ring_9", "pole"), ("cube", "ring_9", "ball_1", "pole"), ("cube", "pole", "ring_9"))]
    out = r.run(plans)
    assert out[1] is None  # a ball on a ring collapses under the rules: the pole after it is never asked
    assert out[0].names == ("cube", "ring_9", "pole") and out[2].names == ("cube", "pole", "ring_9")
    # cube; cube-ring; cube-ring-pole; cube-ring-ball (cut); cube-pole; cube-pole-ring: six placements
    assert r.predictions == 6
    assert r.run(plans[::-1])[::-1] == out and r.predictions == 6  # asked again (the climb's next round): none anew
    assert out[0].height == pytest.approx(_replay(task, oracle, ["cube", "ring_9", "pole"]).height)


@pytest.mark.parametrize("objects", [["pole", "ring_9", "ring_12", "cube", "cup_7_5"],
                                     ["pole", "ring_8", "cup_10_5", "ball_1", "cube"]])
def test_the_climb_from_the_shortest_order_reaches_the_tallest(objects):
    """Started from the order that minimises the height (the rings over the pole), the climb ends at the
    brute-force tallest; started there, it returns that plan itself."""
    task = _task(objects)
    oracle = rule_oracle(task)
    best, _ = brute_force(task, oracle)
    short = task_from_dict({"objects": objects, "objective": {"minimize": "height"}}, "test.yaml")
    worst, states = brute_force(short, oracle)
    start = states[0]
    assert task.goal.score(start) < best - 0.05
    got, how = improve(start, task.root(), task.goal, oracle, task.actions, task.info.identity, 30.0)
    assert task.goal.score(got) == pytest.approx(best) and how.local_optimum and how.improved >= 1
    again, how2 = improve(got, task.root(), task.goal, oracle, task.actions, task.info.identity, 30.0)
    assert again is got and how2.improved == 0 and how2.local_optimum


def test_within_the_slack_the_climb_takes_the_safer_plan():
    """Two orders of equal height; the one the climb starts from risks more (a cube on the ring): the climb moves
    to the safer one, as the search's choice would."""
    task = _task(["cube", "ring_12", "cup_10_5"], max_plan_risk=0.9)
    sizes = {n: (task.info.sizes[n].height, task.info.sizes[n].width) for n in task.objects}
    kinds = {n: task.inventory.instance(n).kind for n in task.objects}
    oracle = RiskyRuleOracle(sizes, kinds, {("ring", "cube"): 0.3}, {})
    risky = _replay(task, oracle, ["cup_10_5", "ring_12", "cube"])
    assert risky.risk == pytest.approx(0.3)
    got, how = improve(risky, task.root(), task.goal, oracle, task.actions, task.info.identity, 30.0)
    assert task.goal.score(got) == pytest.approx(task.goal.score(risky)) and got.risk == pytest.approx(0.0)
