"""Objects drawn from the inventory's families (``families:`` in ``domains/inventory.yaml``) for one scene:
an exploration episode, a scene of single crops, a set of the evaluation's novel-object tier.

A scene's objects are first chosen from the inventory as before; then each is kept with probability
``inventory_share`` and otherwise replaced by a member of its kind's family drawn at random (named
``<kind>_f<j>``, the ``j``-th drawn object of the scene). The draws come from their own random stream,
so the rest of an episode (its order, actions, spawn places) is drawn exactly as without them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from mogan_sym.inventory import Inventory, draw_member, drawn_name, extend_inventory

FAMILY_STREAM = 0x46414D  # the spawn key of the draws' stream ("FAM"), apart from an episode's own
# the novel-object sets' own spawn key ("NOV"): under FAMILY_STREAM, set (seed, size, 0) would draw exactly what
# episode ``size`` of a collection seeded ``seed`` draws (SeedSequence pads its entropy with zeros)
NOVEL_SET_STREAM = 0x4E4F56


@dataclass(frozen=True)
class Draws:
    """How a scene's objects come from the families: the share of inventory objects kept, and whether drawn
    objects must differ from the inventory's sizes (a novel-object test set)."""

    inventory_share: float = 1.0
    novel: bool = False

    def __post_init__(self) -> None:
        if not 0.0 <= self.inventory_share <= 1.0:
            raise ValueError(f"inventory_share: {self.inventory_share:g} is not in [0, 1]")

    @property
    def active(self) -> bool:
        return self.inventory_share < 1.0

    def config(self) -> dict:
        """What a dataset's manifest records of them."""
        return {"inventory_share": self.inventory_share, **({"novel": True} if self.novel else {})}


def draws_rng(seed: int, scene: int) -> np.random.Generator:
    """The families' own random stream of scene (episode) ``scene`` of a collection seeded ``seed``."""
    return np.random.default_rng(np.random.SeedSequence([seed, scene], spawn_key=(FAMILY_STREAM,)))


def replace_with_members(inventory: Inventory, names: Sequence[str], draws: Draws, rng: np.random.Generator,
                         where: str = "families") -> tuple[Inventory, list[str]]:
    """(the inventory with the drawn objects, the scene's names): each of ``names`` kept with probability
    ``draws.inventory_share``, else replaced in place by a member of its kind's family (kinds without a
    family are kept)."""
    out: list[str] = []
    specs: list[dict] = []
    for name in names:
        kind = inventory.instance(name).kind
        if inventory.families.of(kind) is None or rng.random() < draws.inventory_share:
            out.append(str(name))
            continue
        spec = draw_member(inventory, kind, rng, drawn_name(kind, len(specs)), novel=draws.novel)
        specs.append(spec.model_dump())
        out.append(spec.name)
    if not specs:
        return inventory, out
    return extend_inventory(inventory, specs, where, key="drawn"), out


def scene_objects(inventory: Inventory, names: Sequence[str], draws: Draws, seed: int,
                  scene: int) -> tuple[Inventory, list[str]]:
    """:func:`replace_with_members` with scene ``scene``'s own stream of a collection seeded ``seed``."""
    if not draws.active:
        return inventory, [str(n) for n in names]
    return replace_with_members(inventory, names, draws, draws_rng(seed, scene))


def novel_set_rng(seed: int, size: int, index: int) -> np.random.Generator:
    """The random stream of novel-object set ``index`` of ``size`` objects seeded ``seed`` (apart from every
    collection's family draws)."""
    return np.random.default_rng(np.random.SeedSequence([seed, size, index], spawn_key=(NOVEL_SET_STREAM,)))


def pick_instances(inventory: Inventory, mode: str, size: int, rng: np.random.Generator) -> list[str]:
    """``size`` distinct instances of the mode's set, in the set's order (a novel set's first draws)."""
    pool = [i.name for i in inventory.instances(inventory.mode(mode).set)]
    if not 1 <= size <= len(pool):
        raise ValueError(f"size: {size} objects, the {mode} set has {len(pool)}")
    return [pool[i] for i in sorted(rng.choice(len(pool), size=size, replace=False))]


def novel_object_set(inventory: Inventory, mode: str, size: int, seed: int, index: int = 0,
                     novel_share: float = 0.5) -> dict[str, list]:
    """A seeded set of ``size`` objects for the novel-object tier: ``size`` instances drawn from the mode's
    set (:func:`pick_instances`), each replaced in place with probability ``novel_share`` (at least one) by a
    member of its kind's family none of whose sizes is the inventory's. Returns ``{"define": [spec dicts],
    "objects": [names]}``, a goal spec's ``define:`` and ``objects:``."""
    rng = novel_set_rng(seed, size, index)
    names = pick_instances(inventory, mode, size, rng)
    must = int(rng.integers(size))  # the one object replaced whatever the share says
    drawn: list[dict] = []
    out: list[str] = []
    kinds = inventory.families
    for j, name in enumerate(names):
        kind = inventory.instance(name).kind
        replace = kinds.of(kind) is not None and (j == must or rng.random() < novel_share)
        if not replace:
            out.append(name)
            continue
        spec = draw_member(inventory, kind, rng, drawn_name(kind, len(drawn)), novel=True)
        drawn.append(spec.model_dump(exclude_none=True, exclude={"count"}))
        out.append(spec.name)
    for d in drawn:
        d["colour"] = list(d["colour"])
    return {"define": drawn, "objects": out}
