"""Compound graphs: one node per object in placement order, edges by a named rule, self-loops.

One function, :func:`compound_edges`, serves training (boxes measured in simulation) and
planning (boxes from predicted geometry). Rules are ``"<pairs>:<direction>"``:

* pairs ``chain``   -- every consecutive pair (the paper's linear towers);
  ``alg1``          -- consecutive pairs whose boxes intersect or touch (the paper's Algorithm 1);
  ``alg1_all``      -- any pair whose boxes intersect or touch (Algorithm 1 never links a
                       bridge's top to its first leg; this variant does).
* direction ``prev`` -- from each object to the one placed before it (the paper's text);
  ``next``           -- the other way (as Algorithm 1 lists its pairs); ``both``.
"""

from __future__ import annotations

import numpy as np

PAIRS = ("chain", "alg1", "alg1_all")
DIRECTIONS = ("prev", "next", "both")
TOUCH = 0.003  # boxes closer than this (m) on every axis count as touching


def parse_rule(rule: str) -> tuple[str, str]:
    pairs, _, direction = rule.partition(":")
    if pairs not in PAIRS or direction not in DIRECTIONS:
        raise ValueError(f"edge rule {rule!r}: expected <{'|'.join(PAIRS)}>:<{'|'.join(DIRECTIONS)}>")
    return pairs, direction


def boxes_touch(a: np.ndarray, b: np.ndarray, tol: float = TOUCH) -> bool:
    """Whether two AABBs (xmin, ymin, zmin, xmax, ymax, zmax) intersect or lie within ``tol``."""
    return bool(np.all(a[:3] <= b[3:] + tol) and np.all(b[:3] <= a[3:] + tol))


def compound_edges(k: int, rule: str = "chain:prev", boxes: np.ndarray | None = None) -> np.ndarray:
    """(2, E) int64 edge index (source, target) of a k-object compound, self-loops included."""
    pairs, direction = parse_rule(rule)
    if pairs != "chain" and boxes is None and k > 1:
        raise ValueError(f"edge rule {rule!r} needs the objects' boxes")
    links: list[tuple[int, int]] = []  # (later, earlier)
    if pairs == "chain":
        links = [(j, j - 1) for j in range(1, k)]
    elif boxes is None:  # one object at most (checked above): no pair to link
        links = []
    elif pairs == "alg1":
        links = [(j, j - 1) for j in range(1, k) if boxes_touch(boxes[j], boxes[j - 1])]
    else:
        links = [(j, i) for j in range(k) for i in range(j) if boxes_touch(boxes[j], boxes[i])]
    src, dst = [], []
    for later, earlier in links:
        if direction in ("prev", "both"):
            src.append(later)
            dst.append(earlier)
        if direction in ("next", "both"):
            src.append(earlier)
            dst.append(later)
    src += list(range(k))
    dst += list(range(k))
    return np.array([src, dst], dtype=np.int64).reshape(2, -1)
