"""The planners by name: the default (auto) keeps the shipped domains on the search and plans
large tasks bilevel; scripts offer exactly the registered names."""

from pathlib import Path

import pytest

from mogan_sym.oracles.registry import ORACLES
from mogan_sym.planners import PLANNERS, auto_choice, planner
from mogan_sym.planning.spec import load_spec, task_from_dict
from mogan_sym.settings import overridden, settings

DOMAINS = sorted(p for p in Path("domains").glob("*.yaml") if p.name != "inventory.yaml")
LINEAR = ["pole", "ring_12", "ring_10_5", "ring_9", "ring_8", "cup_10_5", "cup_7_5", "cup_6_5", "ball_1", "ball_2",
          "cube"]


@pytest.mark.parametrize("path", DOMAINS, ids=lambda p: p.stem)
def test_every_shipped_domain_stays_on_the_search(path):
    assert auto_choice(load_spec(path)) == "search"


def test_auto_plans_large_tasks_bilevel():
    n = settings().bilevel_above
    spec = {"objective": {"maximize": "height"}, "use_all": False}
    assert auto_choice(task_from_dict({**spec, "objects": LINEAR[:n]}, "t.yaml")) == "search"
    large = task_from_dict({**spec, "objects": LINEAR[:n + 1]}, "t.yaml")
    assert auto_choice(large) == "bilevel"
    with overridden(bilevel_above=n + 1):
        assert auto_choice(large) == "search"


def test_unknown_names_are_refused_with_the_known_ones():
    assert {"search", "bilevel", "auto"} <= PLANNERS.keys() and {"learned", "sim"} <= ORACLES.keys()
    with pytest.raises(ValueError, match="known: search, bilevel"):
        planner("greedy")
