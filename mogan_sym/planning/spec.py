"""Goal specs: YAML files that say which objects, which actions, what to achieve.

```yaml
task: tallest                      # a name for reports
mode: linear                       # inventory mode: its slots, orientations, default model
objects: [pole, ring_12, ring_9, cup_10_5, ball_1]
plugins: [my_goals.py]              # user code registering quantities/constraints (paths relative to this file)
define: []                         # inline objects, in the inventory's object format
actions: {slots: [center], orientations: [up]}   # default: the mode's
use_all: true                      # every object must be placed (default)
max_risk: 0.5                      # cut placements predicted to collapse with this probability
max_plan_risk: 0.5                 # cut plans whose risk 1 - prod(1 - p_i) would pass this (Settings.max_plan_risk)
constraint_doubt: false            # true: a plan's risk also counts the chance, under the model's spread, that a
                                   # constraint (a bridge's even legs) does not hold after all
objective: {maximize: height}      # or {minimize: ...}, {target: height, value: 0.3, tolerance: 0.01},
                                   # {closest: height, value: 0.3};
                                   # tolerance: how far measured may differ from predicted (1 cm; counts exact);
                                   # confidence: 0.9 optimises the value's 90 % one-sided bound, not its mean;
                                   # slack: plans predicted within it of the best count as equally good and the
                                   # least risky of them is chosen (default: the tolerance; a target's: 0)
constraints:                       # any number
  - {quantity: occluded, min: 1}
  - {on: [ball_1, cup_10_5]}       # directly on its top; {in: [ball_1, cup_10_5]}: inside it
  - {bridge: {legs: [left, right], top: center, tolerance: 0.01}}
model: mogan                       # a model under learned/<mode>/, or a path to a model.pt
budget: {expansions: 500000, seconds: 60, width: 64}   # improve_expansions: N stops N expanded states after
                                   # the first plan (the same plan on every run and machine); seconds and
                                   # improve_seconds: wall-clock caps (a busier machine gets another plan);
                                   # dive: true finds a first plan depth first (large tasks, short budgets),
                                   # then searches best bound first
seed: 0                            # the search's (simulator oracle) placement-noise seed
verify: {seeds: [1000]}            # placement-noise seeds of the verification (never the search's)
```
Without ``objective`` the plan least likely to collapse (with ``constraint_doubt``: to fail) among those meeting the constraints. Everything is checked before
a search starts; a mistake is one :class:`SpecError` line naming the file and key.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from mogan_sym.actions import Action, Orientation, action_grid
from mogan_sym.errors import MoganError
from mogan_sym.inventory import DEFAULT_INVENTORY, Inventory, extend_inventory, load_inventory
from mogan_sym.planning.goals import CONSTRAINTS, Constraint, Goal, Objective, QuantityRange, RangeParams, Sense
from mogan_sym.planning.plugins import load_plugin
from mogan_sym.planning.quantities import QUANTITIES, Quantity, Size, TaskInfo
from mogan_sym.planning.search import Budget
from mogan_sym.planning.state import State
from mogan_sym.settings import settings
from mogan_sym.yaml_io import first_error, keys_at, read_yaml, unknown_key, unknown_name

LEARNED = Path(__file__).resolve().parents[2] / "learned"


class SpecError(MoganError):
    """A goal spec that cannot be read, names something unknown, or asks for the impossible."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class ActionsSpec(_Strict):
    slots: list[str] | None = Field(default=None, min_length=1)
    orientations: list[Orientation] | None = Field(default=None, min_length=1)


class BudgetSpec(_Strict):
    expansions: int = Field(default_factory=lambda: settings().expansions, ge=1)
    seconds: float = Field(default_factory=lambda: settings().seconds, gt=0)
    width: int = Field(default_factory=lambda: settings().width, ge=1)
    improve_seconds: float | None = Field(default=None, gt=0)
    improve_expansions: int | None = Field(default=None, ge=1)
    dive: bool = False


class VerifySpec(_Strict):
    seeds: list[int] = Field(default=[1000], min_length=1)


class ObjectiveSpec(BaseModel):
    model_config = ConfigDict(extra="allow")  # the rest are the quantity's own parameters
    maximize: str | None = None
    minimize: str | None = None
    target: str | None = None
    closest: str | None = None  # as close to ``value`` as possible (a target accepts anything within its tolerance)
    value: float | None = None
    tolerance: float | None = Field(default=None, ge=0)  # default: 0.01 for lengths (m), 0 for counts
    confidence: float | None = Field(default=None, ge=0.5, lt=1)  # optimise this one-sided bound, not the mean
    slack: float | None = Field(default=None, ge=0)  # plans predicted within it of the best: the least risky wins


class SpecFile(_Strict):
    task: str = ""
    description: str = ""
    inventory: str | None = None
    mode: str = "linear"
    objects: list[str] = Field(min_length=1)
    plugins: list[str] = []  # .py files (relative to the spec) or modules that register goal types
    define: list[dict[str, Any]] = []
    actions: ActionsSpec = ActionsSpec()
    use_all: bool = True
    max_risk: float = Field(default=0.5, gt=0, le=1)
    max_plan_risk: float = Field(default_factory=lambda: settings().max_plan_risk, gt=0, le=1)
    constraint_doubt: bool = False
    objective: ObjectiveSpec | None = None
    constraints: list[dict[str, Any]] = []
    model: str = "mogan"
    budget: BudgetSpec = Field(default_factory=BudgetSpec)
    seed: int = 0
    verify: VerifySpec = VerifySpec()


@dataclass
class Task:
    """A validated goal spec, ready to search."""

    source: str
    name: str
    inventory: Inventory
    mode: str
    objects: tuple[str, ...]
    actions: tuple[Action, ...]
    goal: Goal
    info: TaskInfo
    model: Path
    budget: Budget
    seed: int
    verify_seeds: tuple[int, ...]
    raw: dict

    @property
    def kinds(self) -> dict[str, str]:
        return dict(self.info.kinds)

    def root(self) -> State:
        return State.empty(self.objects, self.info.identity)

    def with_seed(self, seed: int) -> Task:
        """The same task searched with another placement-noise seed (``--seed``)."""
        if seed in self.verify_seeds:
            raise SpecError("--seed", f"{seed} is one of the verification's seeds {list(self.verify_seeds)}")
        return replace(self, seed=seed)


def _loc(err: ValidationError, model: type[BaseModel], also: tuple[str, ...] = (), prefix: str = "") -> str:
    """``prefix.key.path: what is wrong`` of a failed validation of ``model``; an unknown key is named
    with the nearest key ``model`` (or ``also``: keys read beside it) accepts there."""
    first = first_error(err)
    loc = first["loc"]
    if first["type"] == "extra_forbidden":
        known = keys_at(model, loc[:-1]) + (list(also) if len(loc) == 1 else [])
        msg = unknown_key(loc[-1], known)
    else:
        msg = first["msg"]
    where = (prefix + "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in loc)).lstrip(".")
    return f"{where}: {msg}" if where else msg


def model_path(name: str, mode: str, base: Path = Path(".")) -> Path:
    """A model named in a spec: a path to a model.pt, or a name under learned/<mode>/."""
    if name.endswith(".pt") or "/" in name:
        p = Path(name)
        return p if p.is_absolute() or p.exists() else (base / p)
    return LEARNED / mode / name / "model.pt"


def _quantity(where: str, key: str, name: str, params: dict, info: TaskInfo, also: tuple[str, ...] = ()) -> Quantity:
    if not isinstance(name, str):  # YAML gives any value: a list is not even a key to look up
        raise SpecError(where, f"{key}: a quantity's name (one of {', '.join(sorted(QUANTITIES))}), not {name!r}")
    if name not in QUANTITIES:
        raise SpecError(where, f"{key}: {unknown_name('quantity', name, QUANTITIES)}")
    cls = QUANTITIES[name]
    try:
        p = cls.Params.model_validate(params)
    except ValidationError as e:
        raise SpecError(where, _loc(e, cls.Params, also, key.rsplit('.', 1)[0])) from None
    q = cls(p, info)
    for sub, problem in q.check():
        raise SpecError(where, f"{key.rsplit('.', 1)[0]}.{sub}: {problem}")
    return q


def parse_objective(where: str, spec: ObjectiveSpec | None, info: TaskInfo) -> Objective:
    if spec is None:
        return Objective("satisfy")
    senses: list[Sense] = [s for s in ("maximize", "minimize", "target", "closest") if getattr(spec, s) is not None]
    if len(senses) != 1:
        raise SpecError(where, "objective: give exactly one of maximize, minimize, target, closest")
    sense = senses[0]
    params = dict(spec.model_extra or {})
    q = _quantity(where, f"objective.{sense}", getattr(spec, sense), params, info, tuple(ObjectiveSpec.model_fields))
    tol = q.default_tolerance if spec.tolerance is None else spec.tolerance
    # a target's tolerance already makes every plan within it equally good
    slack = (0.0 if sense == "target" else settings().slack * tol) if spec.slack is None else spec.slack
    if sense in ("maximize", "minimize"):
        if spec.value is not None:
            raise SpecError(where, f"objective.value: only a target or closest takes a value (this objective is {sense})")
        return Objective(sense, q, tolerance=tol, confidence=spec.confidence, slack=slack)
    if spec.value is None:
        raise SpecError(where, f"objective.value: {'a target' if sense == 'target' else 'closest'} needs a value")
    lo, hi = q.limits()
    if sense == "closest":  # any value it can take can be approached; the tolerance is only the promise's
        if spec.value < 0 <= lo:
            raise SpecError(where, f"objective.value: {spec.value:g} {q.unit} is below 0, and {q.label()} is never "
                                   f"negative")
        return Objective("closest", q, spec.value, tol, spec.confidence, slack)
    if not lo - tol <= spec.value <= hi + tol:
        raise SpecError(where, f"objective.value: {spec.value:g} {q.unit} is outside what these objects allow "
                               f"for {q.label()} ({lo:.3f} to {hi:.3f}, e.g. all of them stacked)")
    return Objective("target", q, spec.value, tol, spec.confidence, slack)


def parse_constraint(where: str, i: int, raw: dict, info: TaskInfo, slots: tuple[str, ...]) -> Constraint:
    key = f"constraints[{i}]"
    if "quantity" in raw:
        params = {k: v for k, v in raw.items() if k not in ("quantity", "min", "max")}
        q = _quantity(where, f"{key}.quantity", raw["quantity"], params, info, ("quantity", "min", "max"))
        try:
            rng = RangeParams.model_validate({k: raw[k] for k in ("min", "max") if k in raw})
        except ValidationError as e:
            raise SpecError(where, _loc(e, RangeParams, prefix=key)) from None
        if rng.min is None and rng.max is None:
            raise SpecError(where, f"{key}: a quantity constraint needs min or max")
        if rng.min is not None and rng.max is not None and rng.min > rng.max:
            raise SpecError(where, f"{key}.min: {rng.min:g} is above max {rng.max:g}; no value lies between")
        lo, hi = q.limits()
        for side, v, out in (("min", rng.min, rng.min is not None and rng.min > hi + 1e-9),
                             ("max", rng.max, rng.max is not None and rng.max < lo - 1e-9)):
            if out:
                raise SpecError(where, f"{key}.{side}: {v:g} {q.unit} is outside what these objects allow for "
                                       f"{q.label()} ({lo:.3f} to {hi:.3f})")
        return QuantityRange(rng, q)
    names = ["quantity", *CONSTRAINTS]
    if len(raw) != 1:
        stray = [k for k in raw if k not in names and k not in ("min", "max")]
        if stray:
            raise SpecError(where, f"{key}: {unknown_key(stray[0], names)}")
        raise SpecError(where, f"{key}: expected {{quantity: ..., min/max: ...}} or one constraint name "
                               f"(known: {', '.join(sorted(CONSTRAINTS))})")
    (name, params), = raw.items()
    if name not in CONSTRAINTS:
        raise SpecError(where, f"{key}: {unknown_name('constraint', name, names)}")
    cls = CONSTRAINTS[name]
    if cls.shorthand is not None and not isinstance(params, dict):
        params = {cls.shorthand: params}
    try:
        p = cls.Params.model_validate(params if params is not None else {})
    except ValidationError as e:
        raise SpecError(where, _loc(e, cls.Params, prefix=f"{key}.{name}")) from None
    c = cls(p, info, slots)
    for sub, problem in c.check():
        raise SpecError(where, f"{key}.{name}.{sub}: {problem}")
    return c


def load_spec(path: str | Path, inventory: Inventory | None = None) -> Task:
    """The validated task of a goal-spec file; every problem is one :class:`SpecError` line."""
    path = Path(path)
    return task_from_dict(read_yaml(path, SpecError), str(path), path.parent, inventory)


def _size(s) -> Size:
    """An inventory object's size, with what can pass into or over it and its narrowest section."""
    opening = {"ring": getattr(s, "hole_diameter", 0.0), "cup": s.width}.get(s.kind, 0.0)
    return Size(s.height, s.width, s.depth, opening, getattr(s, "rod_diameter", None))


INVENTORY_KEYS = {"physics", "effects", "camera", "scene", "slots", "modes", "sets"}


def task_from_dict(raw: Any, where: str, base: Path = Path("."), inventory: Inventory | None = None) -> Task:
    """The validated task of a parsed goal spec (``where`` names it in errors; paths are relative to ``base``)."""
    if not isinstance(raw, dict):
        raise SpecError(where, "a goal spec must be a mapping")
    objects = raw.get("objects")
    if INVENTORY_KEYS & set(raw) and isinstance(objects, list) and any(isinstance(o, dict) for o in objects):
        keys = ", ".join(sorted(INVENTORY_KEYS & set(raw)))
        raise SpecError(where, f"this is an object inventory (it has {keys}), not a goal spec; a spec names it "
                               f"with inventory: {Path(where).name}")
    try:
        spec = SpecFile.model_validate(raw)
    except ValidationError as e:
        raise SpecError(where, _loc(e, SpecFile)) from None
    for i, ref in enumerate(spec.plugins):
        load_plugin(ref, where, f"plugins[{i}]", base)
    if inventory is None:
        inv_path = DEFAULT_INVENTORY if spec.inventory is None else (base / spec.inventory)
        inventory = load_inventory(inv_path)
    if spec.define:
        inventory = extend_inventory(inventory, spec.define, where)
    if spec.mode not in inventory.data.modes:
        raise SpecError(where, f"mode: unknown mode {spec.mode!r} (known: {', '.join(sorted(inventory.data.modes))})")
    if len(spec.objects) > inventory.capacity:
        raise SpecError(where, f"objects: {len(spec.objects)} objects, but the inventory area of {inventory.source} "
                               f"holds {inventory.capacity} (scene.inventory_area / scene.spawn_cell)")
    names = {inst.name: inst for inst in inventory.instances()}
    sizes, kinds = {}, {}
    for i, name in enumerate(spec.objects):
        if name not in names:
            raise SpecError(where, f"objects[{i}]: unknown object {name!r} (inventory instances are named like "
                                   f"{', '.join(list(names)[:4])}, ...)")
        if name in kinds:
            raise SpecError(where, f"objects[{i}]: {name!r} is listed twice")
        s = names[name].spec
        sizes[name], kinds[name] = _size(s), s.name
    mode_slots = inventory.slots(spec.mode)
    slot_names = [s.name for s in mode_slots]
    chosen = spec.actions.slots or slot_names
    for i, slot in enumerate(chosen):
        if slot not in slot_names:
            raise SpecError(where, f"actions.slots[{i}]: unknown slot {slot!r} in mode {spec.mode} "
                                   f"(known: {', '.join(slot_names)})")
    slots = tuple(s for s in mode_slots if s.name in chosen)
    orientations = tuple(spec.actions.orientations or inventory.mode(spec.mode).orientations)
    xs = [s.x for s in slots]
    shapes = {n: names[n].kind for n in spec.objects}
    info = TaskInfo(sizes, kinds, spec.use_all, max(xs) - min(xs), shapes=shapes)
    objective = parse_objective(where, spec.objective, info)
    constraints = [parse_constraint(where, i, c, info, tuple(s.name for s in slots))
                   for i, c in enumerate(spec.constraints)]
    named = set(objective.quantity.names() if objective.quantity is not None else ())
    for c in constraints:
        named.update(c.names())
    info = replace(info, named=frozenset(named))
    model = model_path(spec.model, spec.mode, base)
    budget = Budget(**spec.budget.model_dump())
    if spec.seed in spec.verify.seeds:
        raise SpecError(where, f"verify.seeds: {spec.seed} is the search's seed; verification needs seeds the search never saw")
    return Task(where, spec.task or Path(where).stem, inventory, spec.mode, tuple(spec.objects),
                action_grid(slots, orientations), Goal(objective, constraints, spec.use_all, info, spec.max_risk,
                                                   spec.max_plan_risk, spec.constraint_doubt), info, model,
                budget, spec.seed, tuple(spec.verify.seeds), raw)
