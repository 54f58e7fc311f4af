"""Policy ``steer``: exploration steered by a fixed, frozen effect model.

Random exploration ends at the first collapse, so tall compounds are rare (46 of 5000 linear
points at size 8, none past 11), and policy ``undo`` (retry until something stands) still
ends where nothing left stands on the top -- a ball on top and no cup or ring left. Policy
``steer`` is ``undo``'s cycle (a collapse is kept as a data point, then undone, and another
try follows) whose tries are, at every second step on average, ordered by what a frozen model
predicts: least likely to collapse over **two** placements, this one and the best next one
(``1 - (1 - p_now)(1 - min p_next)``), so that it avoids the dead ends greedy retries walk into.
The other steps try in a random order, as ``undo`` does, so collapses stay in the data.

The model sees what the planner's learned oracle sees (the episode's photograph; the compound
as measured after each placement) through the same :class:`LearnedOracle`. It is a fixed
checkpoint: the dataset's manifest (and every card trained on it) holds its hash, and queries
run on one thread, so episode *e* still depends only on (seed, *e*, model) -- not on workers or
the backend.
"""

from __future__ import annotations

import hashlib
import shutil
from collections.abc import Generator, Sequence
from pathlib import Path

import numpy as np
import torch

from mogan_sym.collection.retries import first_standing
from mogan_sym.errors import DatasetError
from mogan_sym.inventory import Inventory
from mogan_sym.models.autoencoder import state_sha256
from mogan_sym.models.checkpoint import card_path, load_autoencoder, load_model
from mogan_sym.models.ensemble import ENSEMBLE_DIR, member_paths
from mogan_sym.models.paths import AE_PATH, LEARNED
from mogan_sym.oracles.learned import LearnedOracle
from mogan_sym.perception.camera import DepthFrame
from mogan_sym.planning.oracle import Query
from mogan_sym.planning.state import State
from mogan_sym.verify import measured_child
from mogan_sym.world import Placement, Scene

STEER_SHARE = 0.5  # the share of steps whose tries the model orders


def steering_autoencoder(model_path: str | Path) -> Path:
    """The autoencoder a steering checkpoint reads features with: a frozen copy beside it
    (``<folder>/autoencoder/model.pt``) where the shipped one was retrained after it, else the shipped one."""
    frozen = Path(model_path).parent / "autoencoder" / "model.pt"
    return frozen if frozen.is_file() else AE_PATH


def freeze_autoencoder(ae_path: str | Path = AE_PATH, learned: str | Path = LEARNED) -> list[Path]:
    """Before the autoencoder at ``ae_path`` is replaced: copy it (and its card) to ``<folder>/autoencoder/``
    beside every steering checkpoint under ``learned`` (``*/steer/model.pt``) that was trained on its features
    and has no frozen copy yet, so that the frozen steering model keeps reading the features it was trained on
    (:func:`steering_autoencoder`). Returns the copies made."""
    ae_path = Path(ae_path)
    if not ae_path.is_file():
        return []
    sha = state_sha256(load_autoencoder(ae_path))
    made = []
    for steer in sorted(Path(learned).glob("*/steer/model.pt")):
        frozen = steer.parent / "autoencoder" / "model.pt"
        if frozen.is_file() or load_model(steer)[1].get("ae_sha256") != sha:
            continue
        frozen.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(ae_path, frozen)
        if card_path(ae_path).is_file():
            shutil.copyfile(card_path(ae_path), card_path(frozen))
        made.append(frozen)
    return made


def steering_sha256(model_path: str | Path, inventory: Inventory | None = None, mode: str | None = None) -> str:
    """The hash of a steering checkpoint (and of its ensemble members and calibration, if any);
    with ``inventory`` and ``mode``, the checkpoint must have been trained for that mode's actions."""
    path = Path(model_path)
    if not path.is_file():
        raise DatasetError("--steer-model", f"{path}: no such checkpoint")
    if inventory is not None and mode is not None:
        _, meta = load_model(path)
        want = [str(a) for a in inventory.actions(mode)]
        if list(meta["actions"]) != want:
            raise DatasetError("--steer-model", f"{path}: trained for actions {', '.join(meta['actions'])}, not "
                                                f"mode {mode}'s ({', '.join(want)})")
    h = hashlib.sha256()
    extra = path.parent / ENSEMBLE_DIR / "card.json"
    for p in member_paths(path) + ([extra] if extra.exists() else []):
        h.update(p.read_bytes())
    return h.hexdigest()


def two_step_risk(oracle: LearnedOracle, state: State, tries: Sequence[tuple[str, int]],
                  actions: Sequence, kinds: dict[str, str]) -> np.ndarray:
    """For each (object, action index) try: the predicted chance that it or the safest next
    placement after it collapses (the try alone when nothing is left after it)."""
    first = oracle.predict([Query(state, n, actions[a]) for n, a in tries])
    nxt, owner = [], []
    for i, ((n, a), o) in enumerate(zip(tries, first)):
        child = state.then(n, actions[a], o, kinds)
        for m in child.left:
            for b in range(len(actions)):
                nxt.append(Query(child, m, actions[b]))
                owner.append(i)
    best = np.zeros(len(tries))
    if nxt:
        best[:] = 1.0
        for i, o in zip(owner, oracle.predict(nxt)):
            best[i] = min(best[i], o.p_collapse)
    p = np.array([o.p_collapse for o in first])
    return 1.0 - (1.0 - p) * (1.0 - best)


def steer_steps(scene: Scene, names: list[str], inventory: Inventory, mode: str, frame: DepthFrame,
                segments: dict[str, np.ndarray], model_path: str | Path,
                rng: np.random.Generator) -> Generator[tuple[str, int], Placement, None]:
    """(object, action index) tries; ``send(placement)`` reports each outcome (as ``undo``)."""
    actions = inventory.actions(mode)
    kinds = {n: inventory.instance(n).spec.name for n in names}
    with _one_thread():
        oracle = LearnedOracle(model_path, inventory, names, actions, frame, segments,
                               ae_path=steering_autoencoder(model_path))
    measured = State.empty(names, kinds)
    while measured.left:
        left = [str(n) for n in rng.permutation(measured.left)]
        tries = [(n, int(rng.integers(len(actions)))) for n in left]
        if rng.random() < STEER_SHARE:
            every = [(n, a) for n in left for a in range(len(actions))]
            with _one_thread():
                risk = two_step_risk(oracle, measured, every, actions, kinds)
            tries, seen = [], set()
            for i in np.argsort(risk, kind="stable"):  # each object once, with its safest action
                if every[i][0] not in seen:
                    seen.add(every[i][0])
                    tries.append(every[i])
        stood = yield from first_standing(scene, tries)
        if stood is None:
            return
        name, a, pl = stood
        measured = measured_child(measured, name, actions[a], pl, kinds)


class _one_thread:
    """Torch on one thread inside the block: the same queries give bit-identical answers on any machine
    layout (a reduction split over threads may round differently)."""

    def __enter__(self) -> None:
        self.saved = torch.get_num_threads()
        torch.set_num_threads(1)

    def __exit__(self, *exc) -> None:
        torch.set_num_threads(self.saved)
