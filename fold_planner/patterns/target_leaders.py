"""The creases that lead a motion to a full target.

A goal that gives every crease (a FOLD file's target) over-determines a continuation that
drives all of them in proportion: the fold angles of a rigid motion are not proportional
(a Miura-ori's mountain and valley angles follow ``tan`` relations), so every step but the
last asks for a configuration that does not exist.  The target itself closes: placed
vertex by vertex (its diagonals and signs from the panels in 3D) it is a configuration,
whose degrees of freedom ``d`` are the null space ``N`` (D, d) of the shared creases'
equations in the stacked diagonals.  Of the goal's creases, the ``d`` whose fold angles
move most independently along ``N`` (QR with column pivoting of ``G N``, ``G`` the fold
angles' Jacobian) fix the configuration near the target: driving them alone to their
target angles reaches it, the rest solved, and the arrival is measured on every crease.
"""

from typing import Dict, Optional, Tuple

import numpy as np
import scipy.linalg

from fold_planner.errors import FoldInputError
from fold_planner.patterns.coupled import CoupledPattern, numerical_rank
from fold_planner.patterns.joint_start import solver_of, vertex_start
from fold_planner.patterns.pattern_charts import charts_at
from fold_planner.patterns.pattern_path import idle

#: Closure (largest ``|M - I|`` entry) up to which a goal giving every crease is a full
#: target, placed as a configuration (a file's rounded angles).
NEAR_TARGET = 1e-3


def full_target(system: CoupledPattern, goal: Dict[int, float]
                ) -> Optional[Tuple[np.ndarray, float]]:
    """``goal`` (FOLD edge -> rad) as crease angles (C,) and their closure when it gives
    every crease of the pattern, not all 0, and closes to ``NEAR_TARGET``; else None."""
    creases = system.pattern.creases.tolist()
    if set(goal) != set(creases) or not any(goal.values()):
        return None
    rho = np.array([goal[e] for e in creases])
    closure = solver_of(system.pattern).closure(rho)
    return (rho, closure) if closure <= NEAR_TARGET else None


def leaders(system: CoupledPattern, goal: Dict[int, float]
            ) -> Optional[Tuple[Dict[int, float], float]]:
    """The goal (FOLD edge -> rad) on its leading creases, its hinges and the creases of
    groups of vertices it leaves flat (held at 0), and the goal's closure, when ``goal``
    is a :func:`full_target` of a pattern with interior vertices; None otherwise (a goal on
    a subset of the creases is driven as it is).

    The derivatives are taken in charts regular at the target (a vertex on a face of its
    DStretch has zero derivatives through its flat triangles there), and as many creases
    lead as ``G N`` has rank (a vertex flat at the target shows no derivative at all)."""
    target = full_target(system, goal) if system.pattern.vertices else None
    if target is None:
        return None
    rho, closure = target
    charts = charts_at(system, rho)
    try:
        x, signs = vertex_start(charts, rho, closure, np.random.default_rng(0))
    except FoldInputError:
        return None
    seen = sorted(charts.seen)
    stacked, order = charts.angles_of(seen)
    along = stacked.linearise(x, np.concatenate(signs), dense=True)[1][order] \
        @ charts.motions(x, signs)
    lead = []
    if along.size:
        r, pivots = scipy.linalg.qr(along.T, pivoting=True, mode='r')
        lead = [seen[p] for p in pivots[:numerical_rank(np.diag(r))]]
    flat = {e: 0.0 for e in idle(system, {e: a for e, a in goal.items() if a})}
    return {**flat, **{e: goal[e] for e in lead + system.hinges().tolist()}}, closure
