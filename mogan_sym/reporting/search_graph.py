"""A drawing of the search graph's best branches: the chosen plan's branch (marked by the search,
``chosen``) and the branches of the next-best plans it found, one column per placement."""

from __future__ import annotations

from pathlib import Path

import networkx as nx


def best_branches(graph: nx.DiGraph, k: int = 8) -> nx.DiGraph:
    """The subgraph of the root-to-plan branches of the chosen plan and the ``k`` best others."""
    plans = sorted((n for n, d in graph.nodes(data=True) if "score" in d and not d.get("chosen")),
                   key=lambda n: -graph.nodes[n]["score"])[:k]
    plans += [n for n, d in graph.nodes(data=True) if d.get("chosen")]
    keep: set[int] = set()
    for n in plans:
        while n is not None and n not in keep:
            keep.add(n)
            n = graph.nodes[n].get("parent")
    sub: nx.DiGraph[int] = nx.DiGraph()
    for n in keep:
        sub.add_node(n, **graph.nodes[n])
    for n in keep:
        parent = graph.nodes[n].get("parent")
        if parent is not None:
            sub.add_edge(parent, n, **graph.edges[parent, n])
    return sub


def draw_best_branches(graph: nx.DiGraph, path: str | Path, k: int = 8, title: str = "") -> Path:
    """Draw :func:`best_branches` to ``path`` (PNG): the chosen plan red, each node labelled with the
    placement that made it, each plan with its score."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sub = best_branches(graph, k)
    pos = nx.multipartite_layout(sub, subset_key="size") if sub.number_of_nodes() > 1 else {0: (0.0, 0.0)}
    depth = max((d["size"] for _, d in sub.nodes(data=True)), default=0)
    width = max((sum(1 for _, d in sub.nodes(data=True) if d["size"] == s) for s in range(depth + 1)), default=1)
    fig, ax = plt.subplots(figsize=(2.2 + 1.9 * depth, 1.2 + 0.55 * width))
    chosen = [n for n, d in sub.nodes(data=True) if d.get("chosen")]
    nx.draw_networkx_edges(sub, pos, ax=ax, edge_color=["#c81e1e" if d.get("chosen") else "#bbbbbb"
                                                        for _, _, d in sub.edges(data=True)],
                           width=[2.5 if d.get("chosen") else 1.0 for _, _, d in sub.edges(data=True)], arrows=False)
    nx.draw_networkx_nodes(sub, pos, ax=ax, node_size=60,
                           node_color=["#c81e1e" if n in chosen else "#4a6fa5" for n in sub.nodes])
    labels = {}
    for n, d in sub.nodes(data=True):
        step = d["plan"].split(" ")[-1] if d["plan"] else "start"
        labels[n] = step + (f"\nscore {d['score']:.3g}" if "score" in d else "")
    nx.draw_networkx_labels(sub, {n: (x, y + 0.03) for n, (x, y) in pos.items()}, labels, ax=ax, font_size=7,
                            verticalalignment="bottom")
    ax.set_title(title or f"best branches of the search ({graph.number_of_nodes()} states; chosen plan in red)",
                 fontsize=9)
    ax.axis("off")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
