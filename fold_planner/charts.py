"""Charts of DSpace: construction trees in which given deformations are regular.

A construction tree is one chart of DSpace.  Where one of its diagonals is at 0 or pi the
chart is super-singular (DESIGN.md section 3): the two halves of the vertex beside that
diagonal turn freely about it, and ``(beta, s)`` do not determine the deformation.  Other
triangulations of the same polygon are other charts, and a deformation super-singular in
one is often regular in another (the flat state of 60-120-120-60 is super-singular in
``fan:0`` and regular in ``fan:1``).

For a set of deformations this module picks the triangulation whose diagonals stay
farthest from 0 and pi: a max-min (bottleneck) triangulation, by dynamic programming over
the sub-polygons ``i..k`` (O(n^3) numpy work, one vectorised step per sub-polygon size,
for ``n <= MAX_DP``; above that, the best fan).
"""

from typing import List, Optional, Sequence, Tuple

import numpy as np

from fold_planner import kinematics
from fold_planner.spherical import cross
from fold_planner.tolerances import REGULAR

#: Largest n for the O(n^3) search over all triangulations; larger folds try the fans.
MAX_DP = 300


def pair_angles(points: np.ndarray) -> np.ndarray:
    """Central angle of every crease pair, shape (n, n), rad.

    Parameters
    ----------
    points : ndarray, shape (n, 3)
        Unit crease directions of one deformation.
    """
    sin = np.linalg.norm(cross(points[:, None, :], points[None, :, :]), axis=-1)
    return np.arctan2(sin, points @ points.T)


def pair_margins(points: np.ndarray) -> np.ndarray:
    """Distance of every crease pair's central angle from 0 and pi, shape (n, n), rad."""
    angle = pair_angles(points)
    return np.minimum(angle, np.pi - angle)


def inside_margins(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """How far every crease pair stays from 0 and pi inside a straight leg, shape (n, n).

    A diagonal moving straight from its value at ``a`` to that at ``b`` (crease
    directions, shape (n, 3) each) is at 0 or pi inside the leg only when it is at the
    same one of them at both ends; the weight is the largest of its margins at the ends
    and half the distance it moves, rad.
    """
    angle_a, angle_b = pair_angles(a), pair_angles(b)
    return np.maximum.reduce([np.minimum(angle_a, np.pi - angle_a),
                              np.minimum(angle_b, np.pi - angle_b),
                              0.5 * np.abs(angle_a - angle_b)])


def tree_margin(tree, points: np.ndarray):
    """Smallest distance of the tree's diagonals from 0 and pi at deformations, rad.

    ``points`` has shape (..., n, 3); the result has shape (...) (a float for one
    deformation), infinite for a tree without diagonals (n = 3).
    """
    beta = kinematics.edge_lengths(tree, points)[..., tree.n:]
    margin = np.min(np.minimum(beta, np.pi - beta), axis=-1, initial=np.inf)
    return float(margin) if margin.ndim == 0 else margin


def best_triangulation(weight: np.ndarray) -> Tuple[float, List[Tuple[int, int, int]]]:
    """The triangulation of the n-gon maximising the smallest weight of its diagonals.

    Parameters
    ----------
    weight : ndarray, shape (n, n)
        Weight of every diagonal ``(i, k)``, ``i < k`` (the upper triangle is read).

    Returns
    -------
    value : float
        The smallest diagonal weight of the result (inf when n = 3).
    triangles : list of (i, j, k)
    """
    n = len(weight)
    w = np.array(weight, dtype=float)
    idx = np.arange(n - 1)
    w[idx, idx + 1] = np.inf                       # polygon sides are no diagonals
    w[0, n - 1] = np.inf
    best = np.full((n, n), -np.inf)
    best[idx, idx + 1] = np.inf
    split = np.zeros((n, n), dtype=int)
    for size in range(2, n):
        i = np.arange(n - size)[:, None]
        k = i + size
        j = i + np.arange(1, size)[None, :]
        value = np.minimum(np.minimum(best[i, j], best[j, k]), np.minimum(w[i, j], w[j, k]))
        pick = np.argmax(value, axis=1)
        rows = np.arange(len(i))
        best[i[:, 0], k[:, 0]] = value[rows, pick]
        split[i[:, 0], k[:, 0]] = j[rows, pick]
    triangles, stack = [], [(0, n - 1)]
    while stack:
        i, k = stack.pop()
        j = int(split[i, k])
        triangles.append((i, j, k))
        stack += [(a, b) for a, b in ((i, j), (j, k)) if b - a >= 2]
    return float(best[0, n - 1]), triangles


def _best_fan(weight: np.ndarray) -> Tuple[float, str]:
    """The fan ``fan:K`` maximising its smallest spoke weight: (value, spec)."""
    n = len(weight)
    w = np.minimum(weight, weight.T)
    spokes = np.ones((n, n), dtype=bool)
    for shift in (-1, 0, 1):
        spokes[np.arange(n), (np.arange(n) + shift) % n] = False
    value = np.where(spokes, w, np.inf).min(axis=1)
    k = int(np.argmax(value))
    return float(value[k]), f'fan:{k}'


def chart_for(fold, points: Sequence[np.ndarray], weight: Optional[np.ndarray] = None):
    """A fold over the tree whose diagonals stay farthest from 0 and pi at ``points``.

    Parameters
    ----------
    fold : SingleVertexFold
        Kept as it is when its own tree is regular (``REGULAR``) at every deformation.
    points : sequence of ndarray, shape (n, 3)
        Crease directions of the deformations the chart must describe.
    weight : ndarray, shape (n, n), optional
        Weights of the diagonals to maximise instead of the smallest margin over
        ``points``.

    Returns
    -------
    chart : SingleVertexFold
        ``fold`` itself or ``fold.with_tree(...)``.
    margin : float
        The chart's smallest diagonal weight, rad.
    """
    own = min(tree_margin(fold.tree, p) for p in points)
    if weight is None and own >= REGULAR:
        return fold, own
    if weight is None:
        weight = np.min([pair_margins(p) for p in points], axis=0)
    if fold.n > MAX_DP:
        value, spec = _best_fan(weight)
        return fold.with_tree(spec), value
    value, triangles = best_triangulation(weight)
    return fold.with_tree([sorted(t) for t in triangles]), value
