"""What a model was trained on, and which of a task's objects lie outside it (importable without torch, so
``scripts/solve.py`` warns before the model loads).

A card's ``coverage`` (written by :func:`training_coverage` when a model is fitted) names the inventory
objects its data held, each with its family parameters (:func:`mogan_sym.inventory.family_spans`), and,
where the data drew objects from the inventory's families, each kind's parameter ranges. An object is
covered when it is one of those objects (the same kind and parameters) or lies, parameter by parameter,
inside its kind's ranges. A card written before families existed has no ``coverage``: its model knows
only the objects of its mode's set in the shipped inventory, and any object a spec defines is new to it.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from mogan_sym.inventory import DEFAULT_INVENTORY, Inventory, family_spans, load_inventory, outside_family

if TYPE_CHECKING:  # pragma: no cover
    from mogan_sym.data.format import Dataset
    from mogan_sym.planning.spec import Task

_UNITS = {"mass": " kg", "taper": "", "lateral_friction": "", "rolling_friction": "", "spinning_friction": ""}


@dataclass(frozen=True)
class Coverage:
    """The objects a model saw (name -> kind and family parameters) and its kinds' ranges (kind -> parameter ->
    (low, high)); ``ranges`` is empty for a model trained on inventory objects only."""

    mode: str
    members: dict[str, dict] = field(default_factory=dict)
    ranges: dict[str, dict[str, tuple[float, float]]] = field(default_factory=dict)
    recorded: bool = True  # False: read from a card without ``coverage`` (the rule for such cards applies)

    def to_dict(self) -> dict:
        return {"mode": self.mode, "members": self.members,
                "families": {k: {p: list(v) for p, v in r.items()} for k, r in self.ranges.items()}}


def training_coverage(sets: Sequence[Dataset]) -> dict:
    """The ``coverage`` of a card for a model trained on ``sets`` (collected dataset folders)."""
    from mogan_sym.data.format import dataset_inventory

    members: dict[str, dict] = {}
    ranges: dict[str, dict[str, list[float]]] = {}
    mode = sets[0].mode
    for ds in sets:
        inv = dataset_inventory(ds)
        families = ds.manifest.get("families")
        kinds = set()
        for inst in inv.instances(inv.mode(ds.mode).set):
            kinds.add(inst.kind)
            if families is None or families["inventory_share"] > 0:
                members[inst.spec.name] = {"kind": inst.kind, **family_spans(inst.spec)}
        if families is not None:
            for kind in sorted(kinds):
                fam = inv.families.of(kind)
                if fam is None:
                    continue
                spans = {p: [lo, hi] for p, (lo, hi) in fam.spans().items()}
                old = ranges.get(kind)
                ranges[kind] = spans if old is None else {p: [min(old[p][0], v[0]), max(old[p][1], v[1])]
                                                          for p, v in spans.items() if p in old}
    return {"mode": mode, "members": members, "families": ranges}


def card_coverage(card: dict) -> Coverage:
    """What the card's model was trained on: its ``coverage``, or for an older card the objects of its
    mode's set in the shipped inventory."""
    cov = card.get("coverage")
    mode = str(card.get("data", {}).get("mode", "linear"))
    if cov is not None:
        return Coverage(cov["mode"], dict(cov["members"]),
                        {k: {p: (float(v[0]), float(v[1])) for p, v in r.items()} for k, r in cov["families"].items()})
    inv = load_inventory(DEFAULT_INVENTORY)
    members = {i.spec.name: {"kind": i.kind, **family_spans(i.spec)} for i in inv.instances(inv.mode(mode).set)}
    return Coverage(mode, members, {}, recorded=False)


def _fmt(param: str, v: float) -> str:
    unit = _UNITS.get(param, " m")
    return f"{v:.4g}{unit}"


def _same(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(
        a[k] == b[k] if isinstance(a[k], str) else math.isclose(a[k], b[k], rel_tol=1e-9, abs_tol=1e-12) for k in a)


def why_untrained(spec, coverage: Coverage, defined: bool = False) -> str | None:
    """Why a model with ``coverage`` was not trained on the object ``spec`` (None when it was): the first
    parameter outside its kind's range, or its kind, or (for a card without ranges) that the spec defines it."""
    mine = {"kind": spec.kind, **family_spans(spec)}
    if coverage.recorded or not defined:
        if any(_same(mine, m) for m in coverage.members.values()):
            return None
    ranges = coverage.ranges.get(spec.kind)
    if ranges is None:
        if not coverage.recorded and defined:
            return "defined in the spec"
        if not coverage.ranges:
            return f"not in the {coverage.mode} set"
        return f"no {spec.kind} was in its training data"
    bad = outside_family(spec, ranges)
    if not bad:
        return None
    param, v, (lo, hi) = bad[0]
    unit = _UNITS.get(param, " m")
    if math.isnan(lo):
        return f"{param} {_fmt(param, v)}, which its {spec.kind}s never had"
    if math.isnan(v):
        return f"no {param} (its {spec.kind}s had {lo:.4g}-{hi:.4g}{unit})"
    if lo == hi:
        return f"{param} {_fmt(param, v)}, not {_fmt(param, lo)}"
    return f"{param} {_fmt(param, v)} outside {lo:.4g}-{hi:.4g}{unit}"


def read_coverage(model_path: str | Path) -> Coverage | None:
    """The coverage of the checkpoint's card (``card.json`` beside it), or None where there is no readable card."""
    try:
        card = json.loads((Path(model_path).parent / "card.json").read_text())
    except (OSError, ValueError):
        return None
    return card_coverage(card) if isinstance(card, dict) else None


def untrained_objects(coverage: Coverage, inventory: Inventory, objects: Sequence[str],
                      defined: Sequence[str] = ()) -> list[tuple[str, str]]:
    """(object, why) for each of ``objects`` (instances of ``inventory``; ``defined``: those a spec defines)
    that a model with ``coverage`` was not trained on."""
    out = []
    for name in objects:
        why = why_untrained(inventory.instance(name).spec, coverage, name in set(defined))
        if why is not None:
            out.append((name, why))
    return out


def coverage_warning(task: Task) -> str | None:
    """One line naming each of the task's objects its model was not trained on, and the parameter (None
    when it was trained on every one, or its checkpoint has no readable card)."""
    coverage = read_coverage(task.model)
    if coverage is None:
        return None
    defined = [str(d.get("name")) for d in task.raw.get("define", []) if isinstance(d, dict)]
    bad = untrained_objects(coverage, task.inventory, task.objects, defined)
    if not bad:
        return None
    listed = "; ".join(f"{name} ({why})" for name, why in bad)
    them = "them" if len(bad) > 1 else "it"
    known = f": it knows only the {coverage.mode} set's objects, and" if not coverage.ranges else ";"
    return (f"warning: {task.source}: model {task.raw.get('model', 'mogan')} was not trained on {listed}{known} "
            f"what it predicts for {them} is extrapolation")
