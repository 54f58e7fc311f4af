"""The learned oracle: autoencoder features of the photographed objects + an effect model.

Queries are answered in wide batches: each queried state's compound graph is assembled once with
numpy (node features are looked up per (object, action) from a table made once; a state's edges
are built once and reused by all its children) and handed to the model as one batch, without
PyG's per-graph collation; the children of one state share its compound (``GraphBatch.query_graph``),
so a model whose networks encode the compound apart from the new object runs that part once per
state. The first object's box comes from perception, not from the model.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch

from mogan_sym.actions import Action
from mogan_sym.errors import MoganError
from mogan_sym.inventory import Inventory
from mogan_sym.models.autoencoder import state_sha256
from mogan_sym.models.checkpoint import load_autoencoder
from mogan_sym.models.ensemble import Ensemble, load_effect_model
from mogan_sym.models.features import DM, encode_objects, with_actions
from mogan_sym.models.graph import compound_edges
from mogan_sym.models.mogan import Mogan
from mogan_sym.models.paths import AE_PATH
from mogan_sym.models.prefix import GraphBatch, extend_many
from mogan_sym.oracles.observe import footprints, object_crops
from mogan_sym.perception.camera import DepthFrame
from mogan_sym.perception.crops import segment_by_mask
from mogan_sym.planning.geometry import Footprint, boxes_from_e1, first_box
from mogan_sym.planning.oracle import Oracle, Outcome, Query, answered
from mogan_sym.planning.state import State

CHUNK = 8192  # graphs per forward pass


class LearnedOracle(Oracle):
    boxes_keep_height = True  # each box keeps its object's perceived height, resting at most on the top

    def __init__(self, model_path: str | Path, inventory: Inventory, objects: Sequence[str],
                 actions: Sequence[Action], frame: DepthFrame, segments: dict[str, np.ndarray] | None = None,
                 ae_path: str | Path = AE_PATH, ensemble: bool = True, weights: str = "mean") -> None:
        ae = load_autoencoder(ae_path)
        self.model, meta = load_effect_model(model_path, state_sha256(ae), ensemble)
        self.members = len(meta.get("members", [model_path]))
        self.weights = weights  # how boxes_from_e1 combines the per-node estimates
        self.name = f"learned:{self.model.name}{f'x{self.members}' if self.members > 1 else ''}:{Path(model_path)}"
        self.edges = meta["edges"]
        model_actions = {str(a): a for a in inventory.actions(_mode_of(meta["actions"], inventory, model_path))}
        ordered = [model_actions[s] for s in meta["actions"]]
        missing = [str(a) for a in actions if str(a) not in model_actions]
        if missing:
            raise MoganError(str(model_path), f"the model was trained for actions {', '.join(meta['actions'])}; "
                                              f"the spec asks for {', '.join(missing)}")
        segments = segment_by_mask(frame) if segments is None else segments
        lost = [n for n in objects if n not in segments]
        if lost:
            raise MoganError("perception", f"objects not seen by the camera: {', '.join(lost)}")
        crops = object_crops(inventory, frame, {n: segments[n] for n in objects})
        self.footprints: dict[str, Footprint] = footprints(frame, {n: segments[n] for n in objects})
        feats = encode_objects(ae, np.stack([crops[n].image for n in objects]),
                               np.stack([crops[n].features for n in objects]))
        self.obj = {n: i for i, n in enumerate(objects)}
        self.act = {a: i for i, a in enumerate(ordered)}
        n_a = len(ordered)
        table = [with_actions(feats, [a] * len(objects), ordered) for a in range(n_a)]
        self.table = np.stack(table, axis=1).astype(np.float32)  # (objects, actions, F)
        self._edges: dict[tuple | int, np.ndarray] = {}
        self._chain = self.edges.startswith("chain:")
        self._offset_cache: dict[tuple, torch.Tensor] = {}
        # geo: each queried child's parent offsets and the place predicted for it, by (names, actions); extended
        # (prefix.extend) only when the child is expanded -- most children never are
        self._extended: dict[tuple, tuple[torch.Tensor, torch.Tensor]] = {}

    def forget(self) -> None:
        """Drop what is cached per search state (edges, prefix offsets): after an observation
        moved boxes, a state key no longer names the same geometry."""
        self._edges.clear()
        self._offset_cache.clear()
        self._extended.clear()

    def _state_edges(self, q: Query) -> np.ndarray:
        # chain rules depend on the compound's size alone; the others on its boxes, so on the state
        key = q.state.size if self._chain else q.state.key
        e = self._edges.get(key)
        if e is None:
            e = compound_edges(q.state.size, self.edges, q.state.boxes)
            self._edges[key] = e
        return e

    def _offsets(self, queries: list[Query], x: np.ndarray, edges: list[np.ndarray]) -> torch.Tensor:
        """Each query's compound offsets (a rise model's sums of prefix rises; a geo model's
        places below the top as it builds the compound itself, with the boxes the camera saw put
        where they were seen), computed once per state and kept: all children of a state share them. A geo
        state that was a queried child takes its parent's, extended by the place predicted for it
        (``prefix.extend``), with no network call."""
        sizes = [q.state.size for q in queries]
        starts = np.concatenate([[0], np.cumsum(sizes)])
        todo: dict[tuple, int] = {}
        grown: dict[tuple, tuple[torch.Tensor, torch.Tensor]] = {}
        for i, q in enumerate(queries):
            key = q.state.key
            if key not in self._offset_cache and key not in todo and key not in grown:
                parent = self._extended.pop((q.state.names, q.state.actions), None)
                if parent is not None:  # a geo model's rollout of the parent, one object longer
                    grown[key] = parent
                else:
                    todo[key] = i
        if grown:  # prefix.extend for all of them at once (the same arithmetic, element by element)
            parents = list(grown.values())
            longer = extend_many([p[0] for p in parents], torch.stack([p[1] for p in parents]))
            self._offset_cache.update(zip(grown, longer))
        if todo:
            idx = list(todo.values())
            k = np.array([sizes[i] for i in idx])
            first = np.concatenate([[0], np.cumsum(k)])
            xs = np.concatenate([x[starts[i]:starts[i + 1]] for i in idx])
            ei = np.concatenate([edges[i] + first[j] for j, i in enumerate(idx)], axis=1)
            g = GraphBatch(torch.from_numpy(xs), torch.zeros((len(idx), xs.shape[1])), torch.from_numpy(ei),
                           torch.from_numpy(np.repeat(np.arange(len(idx)), k)), len(idx))
            known = None  # open loop: nothing was seen, no per-state work
            if any(any(queries[i].state.seen) for i in idx):
                known = torch.from_numpy(np.concatenate([_seen_places(queries[i].state) for i in idx]).astype(np.float32))
            assert isinstance(self.model, Mogan | Ensemble)  # rise and geo models, the ones with compound offsets
            off = self.model.compound_offsets(g, known=known)
            for j, key in enumerate(todo):
                self._offset_cache[key] = off[first[j]:first[j + 1]]
        return torch.cat([self._offset_cache[q.state.key] for q in queries])

    def predict(self, queries: Sequence[Query]) -> list[Outcome]:
        out: list[Outcome | None] = [None] * len(queries)
        deep = []
        for i, q in enumerate(queries):
            if q.state.size == 0:
                fp = self.footprints[q.name]
                out[i] = Outcome(np.zeros((0, 2)), np.zeros((0, 4)), np.zeros((0, 4), dtype=bool), 0.0,
                                 first_box(fp, q.action.slot.x))
            else:
                deep.append(i)
        for start in range(0, len(deep), CHUNK):
            idx = deep[start:start + CHUNK]
            for i, o in zip(idx, self._predict([queries[i] for i in idx])):
                out[i] = o
        return answered(out)

    def _predict(self, queries: list[Query]) -> list[Outcome]:
        if self.model.shares_compounds:  # one compound per state: the encoders run once for all its children
            index: dict[tuple, int] = {}
            compounds: list[Query] = []
            for q in queries:
                if q.state.key not in index:
                    index[q.state.key] = len(compounds)
                    compounds.append(q)
            qg = np.array([index[q.state.key] for q in queries])
        else:
            qg, compounds = np.arange(len(queries)), queries
        sizes = np.array([q.state.size for q in compounds])
        offsets = np.concatenate([[0], np.cumsum(sizes)])
        obj_rows = np.concatenate([[self.obj[n] for n in q.state.names] for q in compounds])
        act_rows = np.concatenate([[self.act[a] for a in q.state.actions] for q in compounds])
        x = self.table[obj_rows, act_rows]
        new = self.table[[self.obj[q.name] for q in queries], [self.act[q.action] for q in queries]]
        edges = [self._state_edges(q) for q in compounds]
        counts = np.array([e.shape[1] for e in edges])
        ei = np.concatenate(edges, axis=1) + np.repeat(offsets[:-1], counts)[None, :]
        batch = np.repeat(np.arange(len(compounds)), sizes)
        g = GraphBatch(torch.from_numpy(x), torch.from_numpy(new), torch.from_numpy(ei), torch.from_numpy(batch),
                       len(compounds), torch.from_numpy(qg) if self.model.shares_compounds else None)
        with torch.inference_mode():
            mode = getattr(self.model, "e1_mode", "node")
            if mode in ("rise", "geo"):  # prefix rises, or the compound's rollout, once per state
                off = self._offsets(compounds, x, edges)
                p = self.model(g, offsets=off)
                if p.place is not None:  # each child's rollout: no network call when it is expanded
                    for j, q in enumerate(queries):
                        self._extended[(q.state.names + (q.name,), q.state.actions + (q.action,))] = \
                            (off[offsets[qg[j]]:offsets[qg[j] + 1]], p.place[j])
            else:
                p = self.model(g)
        rows = np.concatenate([[0], np.cumsum(sizes[qg])])  # each query's (query, node) rows
        e1 = p.e1.numpy().astype(np.float64) / DM
        e1_std = None if p.e1_std is None else p.e1_std.numpy().astype(np.float64) / DM
        e2 = p.e2.numpy().astype(np.float64) / DM
        hit = p.hit.numpy() > 0.0
        p3 = torch.sigmoid(p.e3).numpy().astype(np.float64)
        boxes, spread = boxes_from_e1(np.concatenate([q.state.boxes for q in queries]), e1, rows,
                                      [self.footprints[q.name] for q in queries],
                                      np.array([q.action.slot.x for q in queries]),
                                      np.array([q.state.height for q in queries]), e1_std, self.weights)
        return [Outcome(e1[rows[j]:rows[j + 1]], e2[rows[j]:rows[j + 1]], hit[rows[j]:rows[j + 1]],
                        float(p3[j]), boxes[j], float(spread[j])) for j in range(len(queries))]


def _seen_places(s: State) -> np.ndarray:
    """(k, 2) dm: (bottom, top) of each box of ``s`` the camera saw, NaN for predicted ones.

    A geo model plans on the compound as it would build it itself (the places it learned from
    are measured, and its own rollout is what its errors were measured on; the planner's boxes
    -- perceived heights, clipped to the compound's top -- planned worse: 203 against 214 of
    240 on evaluation seed 0, README "Learning"), except where the camera saw an object."""
    out = np.full((s.size, 2), np.nan)
    for j, seen in enumerate(s.seen):
        if seen:
            out[j] = s.boxes[j, [2, 5]] * DM
    return out


def _mode_of(action_strs: list[str], inventory: Inventory, where: str | Path) -> str:
    for mode in inventory.data.modes:
        if [str(a) for a in inventory.actions(mode)] == list(action_strs):
            return mode
    raise MoganError(str(where), f"no inventory mode has the model's actions {', '.join(action_strs)}")
