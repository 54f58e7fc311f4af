"""The geometric predicates, one rule for planner and verification.

They read a :class:`~mogan_sym.planning.state.State`: predicted effects and boxes during the
search, measured ones when the verification replays the plan. Object ``j`` is judged against
the objects below it by the effects of the placement that put it there.

* inserted(j, i): j's four E2 rays all met i and j's faces lie inside i's (E2 < -tol on every
  side), and j's top is below i's top (E1 top < 0): a ball in a cup, a cup in a larger cup.
* encloses(j, i): all four rays met i, j's faces lie outside i's (E2 > tol), and j's bottom is
  below i's top: a ring over a pole, an upside-down cup over a cube.
* resting_on(j, i): j's bottom within ``tol`` of i's top, and their x-y boxes overlap.
* directly_on(j, i): resting on i with nothing between: no object placed before j stands on i's
  top (or higher) under j and rises above i's top (a ball in a cup that stands on a cube is in the
  cup, not on the cube, though its bottom may lie within ``tol`` of the cube's top).
"""

from __future__ import annotations

import numpy as np

from mogan_sym.planning.state import State

FACE_TOL = 0.002  # m: faces closer than this count as flush, neither inside nor outside
REST_TOL = 0.01  # m


def inserted(s: State, j: int, i: int, tol: float = FACE_TOL) -> bool:
    return bool(s.hit[j][i].all() and (s.e2[j][i] < -tol).all() and s.e1[j][i, 0] < 0.0)


def encloses(s: State, j: int, i: int, tol: float = FACE_TOL) -> bool:
    return bool(s.hit[j][i].all() and (s.e2[j][i] > tol).all() and s.boxes[j, 2] < s.boxes[i, 5] - tol)


def occluded(s: State, j: int) -> bool:
    """Object j is inserted inside some object placed before it."""
    return any(inserted(s, j, i) for i in range(j))


def occluding(s: State, j: int) -> bool:
    """Object j encloses the top part of some object placed before it."""
    return any(encloses(s, j, i) for i in range(j))


def xy_overlap(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(a[0] < b[3] and b[0] < a[3] and a[1] < b[4] and b[1] < a[4])


def resting_on(s: State, j: int, i: int, tol: float = REST_TOL) -> bool:
    return abs(s.boxes[j, 2] - s.boxes[i, 5]) <= tol and xy_overlap(s.boxes[j], s.boxes[i])


def directly_on(s: State, j: int, i: int, tol: float = REST_TOL) -> bool:
    if not resting_on(s, j, i, tol):
        return False
    top = s.boxes[i, 5]
    return not any(s.boxes[k, 2] >= top - tol and s.boxes[k, 5] > top + tol and xy_overlap(s.boxes[k], s.boxes[j])
                   for k in range(j) if k != i)


def height(s: State) -> float:
    return s.height


def distance(s: State, a: str, b: str) -> float:
    """Distance (m) between the box centres of two placed objects."""
    ba, bb = s.boxes[s.index(a)], s.boxes[s.index(b)]
    return float(np.linalg.norm((ba[:3] + ba[3:]) / 2 - (bb[:3] + bb[3:]) / 2))


def covered(s: State, i: int, opaque: list[bool] | None = None, margin: float = 0.005) -> bool:
    """Whether a later object hides i from the top camera: its x-y box contains i's and it
    stands above i's bottom (the geometric estimate; the verification counts pixels). With
    ``opaque``, only the later objects it marks can hide (a ring's hole lets the camera through)."""
    bi = s.boxes[i]
    for j in range(i + 1, s.size):
        if opaque is not None and not opaque[j]:
            continue
        bj = s.boxes[j]
        if (bj[0] <= bi[0] + margin and bj[1] <= bi[1] + margin and bj[3] >= bi[3] - margin
                and bj[4] >= bi[4] - margin and bj[5] >= bi[5]):
            return True
    return False


def rests_on(s: State, a: str, b: str, tol: float = REST_TOL) -> bool:
    """Object ``a`` was placed after ``b`` and rests directly on its top (:func:`directly_on`)."""
    if a not in s.names or b not in s.names:
        return False
    ia, ib = s.index(a), s.index(b)
    return ia > ib and directly_on(s, ia, ib, tol)


def inside(s: State, a: str, b: str) -> bool:
    """Object ``a`` was placed after ``b`` and is inserted inside it (:func:`inserted`; a ball in a
    cup nested in ``b`` is inside ``b`` too)."""
    if a not in s.names or b not in s.names:
        return False
    ia, ib = s.index(a), s.index(b)
    return ia > ib and inserted(s, ia, ib)


def in_order(s: State, names) -> bool:
    """The named objects were placed in this order (others may come between); unplaced ones count as not."""
    if not all(n in s.names for n in names):
        return False
    idx = [s.index(n) for n in names]
    return all(a < b for a, b in zip(idx, idx[1:]))


def leg(s: State, slot: str) -> list[int]:
    """Indices of the objects placed at ``slot``, in order."""
    return [j for j, a in enumerate(s.actions) if a.slot.name == slot]


def bridge_spans(s: State, legs: tuple[str, str], top: str, tol: float) -> list[tuple[int, int, int]]:
    """(top, left support, right support) for each object placed at ``top`` that rests across both
    legs (each on the highest object of one leg placed before it), with the two legs' heights within
    ``tol`` of each other."""
    out = []
    for t in leg(s, top):
        supports = []
        for slot in legs:
            below = [j for j in leg(s, slot) if j < t]
            if not below:
                break
            j = max(below, key=lambda q: s.boxes[q, 5])
            supports.append(j)
        if len(supports) != 2:
            continue
        hl, hr = s.boxes[supports[0], 5], s.boxes[supports[1], 5]
        if abs(hl - hr) <= tol and all(resting_on(s, t, j, tol) for j in supports):
            out.append((t, supports[0], supports[1]))
    return out


def bridge_tops(s: State, legs: tuple[str, str], top: str, tol: float) -> list[int]:
    """Objects placed at ``top`` that rest across both legs (see :func:`bridge_spans`)."""
    return [t for t, _, _ in bridge_spans(s, legs, top, tol)]
