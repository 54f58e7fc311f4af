"""The unified-planning bridge: same plan as the native search, accepted by UP's validator."""

from __future__ import annotations

from pathlib import Path

import pytest

from mogan_sym.planning.spec import load_spec
from mogan_sym.solve import make_oracle, plan
from mogan_sym.up.engine import solve_with_up
from mogan_sym.up.problem import PDDL_HEADER, write_pddl

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("name", ["occluded", "shortest", "bridge"])
def test_up_path_equals_native_and_validates(name):
    task = load_spec(ROOT / "domains" / f"{name}.yaml")
    oracle = make_oracle(task, "learned")
    native = plan(task, oracle)
    via_up = solve_with_up(task, oracle)
    assert via_up.up_valid is True
    assert via_up.plan == native.plan and via_up.status == native.status
    assert via_up.state.height == pytest.approx(native.state.height)


def test_pddl_export_says_what_it_drops(tmp_path):
    task = load_spec(ROOT / "domains" / "tallest.yaml")
    domain, problem = write_pddl(task, tmp_path)
    text = domain.read_text()
    assert text.startswith(PDDL_HEADER) and "(:action place_up" in text and "simulated" in text
    assert "(placed pole)" in problem.read_text() or "placed pole" in problem.read_text()
