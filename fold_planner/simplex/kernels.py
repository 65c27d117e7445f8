"""When the compiled kernels run, and their per-tree arrays.

Numpy's cost per tree level (a few microseconds per array operation) dominates sampling
and placement of large trees: the fan of 1000 creases has 500 levels.  From
``COMPILED_FROM`` creases on, the spherical kind's fast draws and crease directions, and
the placement of Approach One's tetrahedra and of loops, run in numba kernels
(:mod:`fold_planner.simplex.compiled`, :mod:`fold_planner.simplex.compiled_cone`,
:mod:`fold_planner.simplex.compiled_loops`), which
agree with the numpy code to rounding.  Smaller folds (the node's default fold among them)
keep the numpy code and never import numba, so they pay none of its start-up (about 0.5 s
to import numba, about 1 s to load the cached kernels, about 8 s to compile them once into
``__pycache__``; ``make setup`` does that).
"""

from functools import lru_cache
from typing import Optional

import numpy as np

#: Creases from which the compiled kernels are used.
COMPILED_FROM = 100


def compiled_for(n: int) -> bool:
    """Whether a tree of ``n`` creases uses the compiled kernels."""
    return n >= COMPILED_FROM


@lru_cache(maxsize=64)
def tree_arrays(tree):
    """The kernels' arrays of ``tree`` (:func:`fold_planner.simplex.compiled.tree_arrays`),
    cached per tree."""
    from fold_planner.simplex import compiled
    return compiled.tree_arrays(tree)


@lru_cache(maxsize=64)
def _fan_table(key: bytes):
    from fold_planner.simplex import compiled
    return compiled.fan_table(np.frombuffer(key))


def draw(stretch, count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` fast draws of a spherical DStretch pulled towards its Chebyshev centre, as
    :func:`fold_planner.simplex.sampling.sample_fast` draws them (shape (count, n - 3),
    rad), compiled."""
    from fold_planner.simplex import compiled_draws
    arrays = tree_arrays(stretch.tree)
    centre, _ = stretch.chebyshev_center
    return compiled_draws.draw_random(
        np.ascontiguousarray(stretch.sides, dtype=float), np.ascontiguousarray(stretch.below),
        arrays.root_edge, arrays.parent, arrays.children, int(count),
        compiled_draws.seeded(rng), np.ascontiguousarray(centre, dtype=float), True)


def crease_directions(tree, lengths: np.ndarray, signs: np.ndarray, base_panel: int,
                      sides: Optional[np.ndarray] = None) -> np.ndarray:
    """:func:`fold_planner.simplex.kinematics.crease_directions`, compiled; ``sides`` (the
    sector angles, rad) lets a fan reuse their half-angle table."""
    from fold_planner.simplex import compiled
    table = None if sides is None or tree.fan_anchor is None else _fan_table(
        np.ascontiguousarray(sides, dtype=float).tobytes())
    return compiled.crease_directions(tree_arrays(tree), lengths, signs, base_panel, table)


def place_cone(tree, radii: np.ndarray, values: np.ndarray, signs: np.ndarray) -> np.ndarray:
    """Approach One's placement (:func:`fold_planner.simplex.placement.place`), compiled:
    points (..., n, 3), m, from squared edge lengths (..., 2 n - 3), m^2, and signs."""
    from fold_planner.simplex import compiled_cone
    return compiled_cone.place_cone(tree_arrays(tree), radii, values, signs)


def place_loop(tree, values: np.ndarray, orientation: np.ndarray, hinges=None) -> np.ndarray:
    """A loop's placement (:func:`fold_planner.simplex.placement.place`), compiled: in the
    plane (``hinges`` None; signs) or in space (``hinges``: ``placement._hinges`` by
    triangle id; dihedral angles, rad); points (..., n, 2 or 3), m."""
    from fold_planner.simplex import compiled_loops
    arrays = tree_arrays(tree)
    if hinges is not None:
        hinges = tuple(np.ascontiguousarray(h[arrays.order], dtype=dtype) for h, dtype in
                       zip(hinges, (np.int64, np.int64, float)))
    return compiled_loops.place_loop(arrays, hinges, values, orientation)


def warm() -> None:
    """Compile (or load from the cache) every kernel the package runs, on a small fold of
    ``COMPILED_FROM`` creases: fan and level placement, draws, tetrahedra; and the face
    penetration test of large crease patterns."""
    from fold_planner.patterns import compiled_faces
    from fold_planner.simplex.construction_tree import balanced
    from fold_planner.systems.loops import PlanarLoop, SpatialLoop
    from fold_planner.systems.vertex_fold import SingleVertexFold
    from fold_planner.systems.vertex_tetrahedra import TetrahedralVertexFold
    n = COMPILED_FROM
    for tree in ('fan:0', balanced(n)):
        fold = SingleVertexFold(np.full(n, 2 * np.pi / n), tree)
        fold.sample(2, rng=0).crease_directions
        TetrahedralVertexFold(fold).sample(2, rng=0)
        for loop in (PlanarLoop(np.ones(n), tree), SpatialLoop(np.ones(n), tree)):
            loop.sample(2, rng=0).points
    compiled_faces.warm()
