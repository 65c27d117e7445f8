"""Starts of the coupled solve from fold angles, for patterns whose vertex-by-vertex start
misses (cycles of vertices whose single-vertex choices do not agree, e.g. the
waterbomb tessellation).

Loop closure in fold angles (:class:`~fold_planner.patterns.joint_angles.JointAngleSolver`)
is solved from a random point on the assignment's side, of the driven creases' size, with
the driven creases held; the panels placed from those fold angles give every vertex's crease
directions, hence its diagonals and signs (``SingleVertexFold.inverse``), moved into its
DStretch if rounding left them a hair outside.  The coupled solve then makes the shared
creases agree with every vertex exact; the start itself is only a guess.
"""

from functools import lru_cache
from typing import Dict, List, Optional, Sequence, Tuple

import numpy as np

from fold_planner import budget
from fold_planner.errors import GoalUnreachableError
from fold_planner.geometry.spherical import unit
from fold_planner.patterns.coupled import CoupledPattern
from fold_planner.patterns.crease_pattern import CreasePattern
from fold_planner.patterns.flat_cone import FlatCone
from fold_planner.patterns.joint_angles import JointAngleSolver
from fold_planner.patterns.pattern_kinematics import panel_poses, panel_tree, vertex_coords
from fold_planner.simplex.kinematics import triangle_determinants
from fold_planner.simplex.sampling import random_signs

#: Closure (|M - I|) a fold-angle solution must reach to serve as a start (the coupled
#: solve makes it exact), and the closure to which a path's bounded steps polish theirs
#: (the coupled solve then moves no crease by more than about it).
CLOSED, POLISHED = 1e-5, 1e-12
#: Trust-region steps of one round of the fold-angle solve, and the most rounds (a round
#: runs only while the last one halved the closure).
EVALUATIONS = 60
ROUNDS = 6
#: Random start: every free crease within this share of the largest driven angle, on its
#: assignment's side (a start near flat; far starts run into +-pi).
SHARE = 0.05
#: Halvings of the share by which diagonals rounded out of DStretch move back in.
BISECTIONS = 50


@lru_cache(maxsize=8)
def solver_of(pattern: CreasePattern) -> JointAngleSolver:
    """The fold-angle solver of ``pattern`` (kept for the last few patterns)."""
    return JointAngleSolver(pattern)


@lru_cache(maxsize=8)
def cone_of(pattern: CreasePattern) -> FlatCone:
    """The second-order conditions of ``pattern``'s flat state (kept for the last few)."""
    return FlatCone(solver_of(pattern))


def _inside(fold, beta: np.ndarray) -> np.ndarray:
    """Diagonals ``beta`` of ``fold`` moved towards its Chebyshev centre by the least share
    (found by bisection) that puts them inside its DStretch."""
    a, b = fold.stretch.matrix
    if not fold.dof or np.min(b - a @ beta) >= 0.0:
        return beta
    towards = fold.stretch.chebyshev_center[0] - beta
    low, high = 0.0, 1.0
    for _ in range(BISECTIONS):
        mid = 0.5 * (low + high)
        low, high = (low, mid) if np.min(b - a @ (beta + mid * towards)) >= 0.0 else (mid, high)
    return beta + high * towards


def polished(solver: JointAngleSolver, driven: Dict[int, float], rho: np.ndarray,
             closed: float = POLISHED) -> Tuple[np.ndarray, float]:
    """Rounds of the bounded fold-angle solve from crease angles ``rho`` (C,) with the
    ``driven`` creases held, while each halves the closure, to ``closed`` or ``ROUNDS``:
    the crease angles and their closure."""
    closure = np.inf
    for _ in range(ROUNDS):
        budget.check()
        rho = solver.bounded(driven, rho, evaluations=EVALUATIONS)
        closure, last = solver.closure(rho), closure
        if closure <= closed or closure > 0.5 * last:
            break
    return rho, closure


def bounded_start(system: CoupledPattern, driven: Dict[int, float],
                  rng: np.random.Generator) -> Tuple[np.ndarray, float]:
    """Crease angles (C,) that close to ``CLOSED`` with the ``driven`` creases held and the
    assignment kept, and their closure: from a random direction that meets the flat
    state's second-order conditions (:class:`~fold_planner.patterns.flat_cone.FlatCone`),
    else from a random fold near flat.

    Raises
    ------
    GoalUnreachableError
        The fold-angle solve did not close.
    """
    pattern = system.pattern
    start = cone_of(pattern).direction(driven, rng)
    if start is None:
        letters = pattern.doc.edges_assignment[pattern.creases]
        size = max((abs(a) for a in driven.values()), default=0.1)
        side = np.where(letters == 'M', -1.0, np.where(letters == 'V', 1.0, random_signs(
            rng, letters.shape).astype(float)))
        start = side * rng.uniform(0.0, SHARE * size, len(letters))
    rho, closure = polished(solver_of(pattern), driven, start, CLOSED)
    if closure > CLOSED:
        raise GoalUnreachableError(f'goal: no fold-angle start (closure {closure:.3g})')
    return rho, closure


def vertex_directions(pattern: CreasePattern, rho: np.ndarray) -> List[np.ndarray]:
    """Per interior vertex, its creases' vectors (n, 3) from the panels placed in 3D from
    crease angles ``rho`` (C,), m."""
    angles = np.zeros(len(pattern.doc.edges_vertices))
    angles[pattern.creases] = rho
    coords = vertex_coords(pattern, *panel_poses(pattern, angles, panel_tree(pattern)))
    ends = pattern.doc.edges_vertices
    return [coords[[int(b if a == v.vertex else a) for a, b in ends[v.edges]]]
            - coords[v.vertex] for v in pattern.vertices]


def vertex_start(system: CoupledPattern, rho: np.ndarray, closure: float,
                 rng: np.random.Generator, like: Optional[Sequence[np.ndarray]] = None,
                 ahead: Optional[np.ndarray] = None) -> Tuple[np.ndarray, List[np.ndarray]]:
    """Stacked diagonals and per-vertex signs of crease angles ``rho`` (C,) that close to
    ``closure``: every vertex's inverse kinematics from the panels placed in 3D, moved into
    its DStretch.  A singular triangle's sign is that of its orientation at the crease
    angles ``ahead`` (C,; a guess of where the motion goes, which need not close), else from
    ``like`` (per-vertex signs), else random."""
    pattern = system.pattern
    later = vertex_directions(pattern, ahead) if ahead is not None else None
    betas, signs = [], []
    for k, (v, points) in enumerate(zip(pattern.vertices, vertex_directions(pattern, rho))):
        beta, sign = v.fold.inverse(points, atol=max(1e-6, 1e3 * closure))
        betas.append(_inside(v.fold, beta))
        if later is not None:
            turn = np.sign(triangle_determinants(v.fold.tree, unit(later[k]))).astype(np.int8)
            sign = np.where(sign == 0, turn, sign)
        either = random_signs(rng, sign.shape) if like is None else like[k]
        signs.append(np.where(sign == 0, either, sign).astype(np.int8))
    return (np.concatenate(betas) if betas else np.zeros(0)), signs
