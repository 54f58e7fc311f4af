"""Telescoping E1 over a compound's prefixes (MOGAN's ``e1="rise"`` mode).

For compound objects 0..k-1 in placement order and a new object n,

    top_n - top_i       = (top_n - top_{k-1})       + sum_{j=i+1}^{k-1} (top_j - top_{j-1})
    bottom_i - bottom_n = (bottom_{k-1} - bottom_n) + sum_{j=i+1}^{k-1} (bottom_{j-1} - bottom_j)

and each bracket is the E1 of one placement against the object placed just before it -- its
*rise*. So a network that predicts only the rise of a placement over the compound's last object
gives every node's E1 when it is also run on the compound's own prefixes (objects 0..j-1 with
object j as the new one). A deep node's E1 becomes a sum of rises, each learned from what is
plentiful in the data (the last object of every point), instead of one regression that has to
carry the heights of everything above a node through a few graph layers. It holds exactly as
long as nothing below moves when an object is placed -- true of every placement that did not
collapse, up to the settling noise.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import torch


@dataclass
class GraphBatch:
    """The attributes the effect networks read from a PyG batch (also the learned oracle's).

    ``query_graph`` (Q,): when given, ``new`` holds Q queries and query q places ``new[q]`` on
    compound ``query_graph[q]`` -- the children of one planner state share its compound, whose
    graph layers then run once for all of them (:class:`QueryRows`). Without it, graph g's new
    object is ``new[g]`` (a PyG batch of placements).
    """

    x: torch.Tensor
    new: torch.Tensor
    edge_index: torch.Tensor
    batch: torch.Tensor
    num_graphs: int
    query_graph: torch.Tensor | None = None
    gcn_edges: tuple[torch.Tensor, torch.Tensor] | None = None  # filled once by mogan.gcn_edges


def graph_layout(batch_vec: torch.Tensor, num_graphs: int) -> tuple[torch.Tensor, torch.Tensor]:
    """(sizes (B,), first node index (B,)) of a batch whose nodes are grouped by graph."""
    sizes = torch.bincount(batch_vec, minlength=num_graphs)
    return sizes, torch.cumsum(sizes, 0) - sizes


@dataclass
class QueryRows:
    """Where each query's outputs come from: per-node outputs are one row per (query, node of its
    compound), queries in order and each compound's nodes in placement order (the layout of a
    batch with one graph per query)."""

    graph: torch.Tensor  # (Q,) each query's compound
    query: torch.Tensor  # (M,) each row's query
    node: torch.Tensor  # (M,) each row's compound node
    last: torch.Tensor  # (Q,) the last node of each query's compound

    @property
    def num_queries(self) -> int:
        return self.graph.numel()


def query_rows(batch) -> QueryRows:
    """The rows of ``batch``'s queries (``GraphBatch.query_graph``; one per graph without it)."""
    sizes, first = graph_layout(batch.batch, batch.num_graphs)
    last = first + sizes - 1
    qg = getattr(batch, "query_graph", None)
    if qg is None:
        return QueryRows(torch.arange(batch.num_graphs), batch.batch, torch.arange(batch.batch.numel()), last)
    k = sizes[qg]
    query = torch.repeat_interleave(torch.arange(qg.numel()), k)
    local = torch.arange(int(k.sum())) - torch.repeat_interleave(torch.cumsum(k, 0) - k, k)
    return QueryRows(qg, query, first[qg][query] + local, last[qg])


def prefixes(x: torch.Tensor, edge_index: torch.Tensor, batch_vec: torch.Tensor,
             num_graphs: int) -> tuple[GraphBatch, torch.Tensor, torch.Tensor]:
    """Every proper prefix of every graph as a batch of its own.

    Prefix (g, j), j = 1..k_g-1, holds graph g's nodes 0..j-1 (and the edges among them) with
    node j as its new object. Returns the batch, each prefix's graph ``g`` and its ``j``.
    """
    sizes, first = graph_layout(batch_vec, num_graphs)
    per = (sizes - 1).clamp_min(0)
    n_pref = int(per.sum())
    g_of = torch.repeat_interleave(torch.arange(num_graphs), per)
    j_of = torch.arange(n_pref) - torch.repeat_interleave(torch.cumsum(per, 0) - per, per) + 1
    p_of_node = torch.repeat_interleave(torch.arange(n_pref), j_of)
    local = torch.arange(int(j_of.sum())) - torch.repeat_interleave(torch.cumsum(j_of, 0) - j_of, j_of)
    nodes = first[g_of][p_of_node] + local
    # edges: each edge of graph g, once per prefix of g that holds both its ends
    src, dst = edge_index
    g_edge = batch_vec[src]
    reach = torch.maximum(src, dst) - first[g_edge] + 1  # the shortest prefix holding the edge
    reps = (sizes[g_edge] - reach).clamp_min(0)  # prefixes j = reach..k-1
    e_id = torch.repeat_interleave(torch.arange(src.numel()), reps)
    j_e = reach[e_id] + torch.arange(int(reps.sum())) - torch.repeat_interleave(torch.cumsum(reps, 0) - reps, reps)
    pref_start = torch.cumsum(per, 0) - per  # first prefix id of each graph
    p_e = pref_start[g_edge[e_id]] + j_e - 1
    node_start = torch.cumsum(j_of, 0) - j_of  # first node of each prefix in the prefix batch
    shift = node_start[p_e] - first[g_edge[e_id]]
    ei = torch.stack([src[e_id] + shift, dst[e_id] + shift])
    return GraphBatch(x[nodes], x[first[g_of] + j_of], ei, p_of_node, n_pref), g_of, j_of


def telescope(rise_new: torch.Tensor, rise_pref: torch.Tensor, g_of: torch.Tensor, j_of: torch.Tensor,
              batch_vec: torch.Tensor, num_graphs: int) -> torch.Tensor:
    """Per-node E1 (N, 2) from the rise of each graph's new object (B, 2) and of each prefix."""
    sizes, first = graph_layout(batch_vec, num_graphs)
    # R[g, j] = rise of prefix (g, j) at flat row first[g] + j (row first[g] holds 0)
    rows = torch.zeros(batch_vec.numel(), rise_new.shape[1], dtype=rise_new.dtype)
    rows = rows.index_put((first[g_of] + j_of,), rise_pref)
    incl = torch.cumsum(rows, 0)
    before = incl[first] - rows[first]  # cumulative sum before each graph's first row
    within = incl - before[batch_vec]  # sum_{j=1}^{i} R[g, j] for node i
    total = within[first + sizes - 1]  # sum over all j of graph g
    return rise_new[batch_vec] + total[batch_vec] - within


def rollout(step: Callable[[GraphBatch, torch.Tensor], torch.Tensor], x: torch.Tensor, edge_index: torch.Tensor, batch_vec: torch.Tensor, num_graphs: int,
            height0: torch.Tensor, known: torch.Tensor | None = None, members: int | None = None) -> torch.Tensor:
    """(N, 2) dm: each node's (T - top_i, bottom_i - T) below its compound's top T, as the model
    itself would have built the compound (MOGAN's ``e1="geo"`` mode).

    Object 0 stands on the table (bottom 0, top ``height0`` of its graph, (B,) dm); object j is
    placed on objects 0..j-1 where ``step(prefix, offsets)`` says, (B', 2) = (top_j - T, T -
    bottom_j) for each prefix batch, fed the offsets it predicted itself for the nodes below.
    ``known`` (N, 2) dm, the (bottom, top) of nodes whose place is known (observed; NaN where
    not), replaces what the model would have built for them, and the objects above build on it.
    ``members`` K: an ensemble's K rollouts at once (each node's features ``x`` (N, K, F), the
    offsets (N', K, 2) and ``step``'s answers (B', K, 2), the result (N, K, 2)).
    """
    sizes, first = graph_layout(batch_vec, num_graphs)
    n = batch_vec.numel()
    extra = () if members is None else (members,)
    local = torch.arange(n) - first[batch_vec]
    top = torch.zeros((n, *extra), dtype=x.dtype)
    bottom = torch.zeros((n, *extra), dtype=x.dtype)
    h0 = height0[sizes > 0]
    top[first[sizes > 0]] = h0 if members is None else h0[:, None].to(x.dtype)
    seen = None if known is None else ~torch.isnan(known).any(1)

    def force(where: torch.Tensor) -> None:
        if seen is not None:
            assert known is not None  # seen is known's mask
            m = seen[where]
            b, t = known[where[m], 0], known[where[m], 1]
            bottom[where[m]], top[where[m]] = (b, t) if members is None else (b[:, None], t[:, None])

    force(first[sizes > 0])

    def offsets_of(nodes: torch.Tensor, graph_of: torch.Tensor, m: int) -> tuple[torch.Tensor, torch.Tensor]:
        index = graph_of if members is None else graph_of[:, None].expand(-1, members)
        t = torch.full((m, *extra), -1e9, dtype=x.dtype).scatter_reduce(0, index, top[nodes], "amax")
        return torch.stack([t[graph_of] - top[nodes], bottom[nodes] - t[graph_of]], dim=-1), t

    src, dst = edge_index
    for j in range(1, int(sizes.max()) if n else 1):
        graphs = (sizes > j).nonzero().flatten()
        keep = (sizes[batch_vec] > j) & (local < j)
        nodes = keep.nonzero().flatten()
        remap = torch.full((n,), -1, dtype=torch.long)
        remap[nodes] = torch.arange(nodes.numel())
        rank = torch.cumsum(sizes > j, 0) - 1
        graph_of = rank[batch_vec[nodes]]
        e = keep[src] & keep[dst]
        off, t = offsets_of(nodes, graph_of, graphs.numel())
        prefix = GraphBatch(x[nodes], x[first[graphs] + j], remap[edge_index[:, e]], graph_of, graphs.numel())
        u = step(prefix, off)
        top[first[graphs] + j] = t + u[..., 0]
        bottom[first[graphs] + j] = t - u[..., 1]
        force(first[graphs] + j)
    return offsets_of(torch.arange(n), batch_vec, num_graphs)[0]


def extend(offsets: torch.Tensor, place: torch.Tensor) -> torch.Tensor:
    """A compound's geo offsets with one more object: (k + 1, ..., 2) dm from the compound's own
    ``offsets`` (k, ..., 2), (T - top_i, bottom_i - T) below its top T, and the new object's
    ``place`` (..., 2), (top_n - T, T - bottom_n), as the E1 network predicts it on that compound
    (the trailing dims: an ensemble's members). The new top is max(T, top_n). Equal to
    :func:`rollout` of the longer compound whenever a prefix's edges are the compound's among
    its nodes (every rule, as long as adding an object leaves the boxes below as they were: a
    planner's children), so a planner extends a parent's rollout instead of repeating it."""
    return extend_many([offsets], place.unsqueeze(0))[0]


def extend_many(offsets: list[torch.Tensor], places: torch.Tensor) -> list[torch.Tensor]:
    """:func:`extend` of many compounds at once (the learned oracle's children of a round): ``offsets`` one
    (k_s, ..., 2) tensor per compound, ``places`` (S, ..., 2), in a few batched operations."""
    sizes = [o.shape[0] for o in offsets]
    d = places[..., 0].clamp(min=0.0)
    below = torch.cat(offsets) + torch.repeat_interleave(torch.stack([d, -d], dim=-1), torch.tensor(sizes), dim=0)
    new = torch.stack([d - places[..., 0], -places[..., 1] - d], dim=-1)
    return [torch.cat([b, n.unsqueeze(0)]) for b, n in zip(torch.split(below, sizes), new)]
