"""Policy ``deep``: a depth-first search over placements that also undoes placements that stood."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from mogan_sym.collection.retries import backtracking, first_standing


@dataclass
class _Placement:
    e3: bool


class _RuleScene:
    """Stands in for a Scene: a placement stands when the rule allows the new object on the top one
    (anything stands on the table); collapsed objects stay placed until the policy restores."""

    def __init__(self, stands_on: dict[str, set[str]]) -> None:
        self.stands_on, self.placed, self.saves, self.next_id = stands_on, [], {}, 0

    def save(self):
        self.next_id += 1
        self.saves[self.next_id] = list(self.placed)
        return self.next_id

    def restore(self, sid) -> None:
        self.placed = list(self.saves[sid])

    def forget(self, sid) -> None:
        del self.saves[sid]

    def place(self, name: str) -> _Placement:
        top = self.placed[-1] if self.placed else None
        ok = top is None or top in self.stands_on.get(name, set())
        self.placed.append(name)
        return _Placement(not ok)


def _run(policy, scene: _RuleScene) -> list[tuple[str, tuple[str, ...]]]:
    """Drive a policy generator against the rule scene: (object tried, compound it was tried on)."""
    tries, pl = [], None
    while True:
        try:
            name, _ = next(policy) if pl is None else policy.send(pl)
        except StopIteration:
            return tries
        tries.append((name, tuple(scene.placed)))
        pl = scene.place(name)


# the only order of all four that stands: d, c, b, a (anything stands on the table)
RULE = {"c": {"d"}, "b": {"c"}, "a": {"b"}}


def _greedy(scene, names, rng):
    left = list(names)
    while left:
        stood = yield from first_standing(scene, ((n, 0) for n in rng.permutation(left)))
        if stood is None:
            return
        left.remove(stood[0])


@pytest.mark.parametrize("seed", range(8))
def test_deep_finds_the_one_order_that_stands_and_forgets_every_saved_scene(seed):
    scene = _RuleScene(RULE)
    tries = _run(backtracking(scene, "abcd", 1, np.random.default_rng(seed), width=4), scene)
    assert scene.placed == ["d", "c", "b", "a"]
    assert not scene.saves, "every saved scene is forgotten"
    # each try starts from a compound that stood: a prefix of some standing order under the rule
    for _, below in tries:
        assert all(b in RULE.get(a, set()) for b, a in zip(below, below[1:]))


def test_greedy_undo_ends_where_deep_goes_on():
    ends = []
    for seed in range(8):
        scene = _RuleScene(RULE)
        _run(_greedy(scene, "abcd", np.random.default_rng(seed)), scene)
        ends.append(len(scene.placed))
    assert min(ends) < 4, "greedy undo stops short of the whole set for some orders"


def test_deep_stops_after_its_tries_and_backs_up_after_width_objects():
    scene = _RuleScene(RULE)
    tries = _run(backtracking(scene, "abcd", 1, np.random.default_rng(0), max_tries=5, width=4), scene)
    assert len(tries) == 5 and not scene.saves
    # width 1: one object a level; with no standing order among those, the search ends early
    scene = _RuleScene({})  # nothing stands on anything
    tries = _run(backtracking(scene, "abcd", 1, np.random.default_rng(0), width=1), scene)
    assert len(tries) == 2 and not scene.saves  # one on the table, one on it (collapsed), then back up to the root


def test_deep_episode_backs_up_over_placements_that_stood(inventory, monkeypatch):
    """A real episode (cut to 40 tries): some placement that stood is later undone, and the next try
    starts from the same compound (objects, actions, boxes) as the earlier point at that size."""
    from mogan_sym.collection import exploration

    monkeypatch.setattr(exploration, "DEEP_TRIES", 40)
    ep = exploration.run_episode(inventory, "linear", 5, 0, "deep")
    assert len(ep.points["pt_k"]) == 39  # the first placement (on the table) is no data point
    k, e3 = ep.points["pt_k"], ep.points["pt_e3"]
    assert int(k.max()) >= 9
    rows = np.concatenate([[0], np.cumsum(k)])
    backed = [p for p in range(len(k) - 1) if k[p + 1] < k[p] + (0 if e3[p] else 1)]
    assert backed, "the search backed up over a standing placement"
    for p in backed:
        q = max(i for i in range(p + 1) if k[i] == k[p + 1])  # the last try from a compound of that size
        here, nxt = slice(rows[q], rows[q + 1]), slice(rows[p + 1], rows[p + 2])
        assert ep.rows["cp_obj"][here].tolist() == ep.rows["cp_obj"][nxt].tolist()
        assert ep.rows["cp_action"][here].tolist() == ep.rows["cp_action"][nxt].tolist()
        assert np.allclose(ep.rows["cp_aabb"][here], ep.rows["cp_aabb"][nxt], atol=2e-3)


def test_the_test_sets_deep_part_is_scored_with_tall_at_sizes_9_and_up():
    from mogan_sym.collection.testset import PARTS, SCORED, size_rule

    deep = next(p for p in PARTS["linear"] if p.name == "deep")
    assert deep.policy == "deep" and deep.seed not in {p.seed for p in PARTS["linear"] if p.name != "deep"}
    assert "deep" in SCORED["linear"]
    assert [size_rule("linear", "deep", k) for k in (8, 9, 13)] == [False, True, True]
