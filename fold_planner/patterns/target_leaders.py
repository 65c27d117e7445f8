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

from typing import Dict, Optional

import numpy as np
import scipy.linalg

from fold_planner.errors import FoldInputError
from fold_planner.patterns.coupled import CoupledPattern, RANK
from fold_planner.patterns.joint_start import solver_of, vertex_start

#: Closure (|M - I|) up to which a full goal is placed as a configuration (a rounded file).
CLOSES = 1e-6


def leaders(system: CoupledPattern, goal: Dict[int, float]) -> Optional[Dict[int, float]]:
    """The goal (FOLD edge -> rad) on its leading creases and its hinges, when ``goal``
    gives every crease of the pattern and closes to ``CLOSES``; None otherwise (a goal on
    a subset of the creases is driven as it is)."""
    pattern = system.pattern
    creases = pattern.creases.tolist()
    if set(goal) != set(creases) or not system.pattern.vertices:
        return None
    rho = np.array([goal[e] for e in creases])
    closure = solver_of(pattern).closure(rho)
    if closure > CLOSES:
        return None
    try:
        x, signs = vertex_start(system, rho, closure, np.random.default_rng(0))
    except FoldInputError:
        return None
    jac = system.residual_function(signs, {})(x)[1].toarray()
    null = _null_space(jac, len(x))
    seen = sorted(system.seen)
    stacked, order = system.angles_of(seen)
    angles = stacked.linearise(x, np.concatenate(signs), dense=True)[1][order]   # (S, D)
    lead = []
    if null.shape[1]:
        pivots = scipy.linalg.qr((angles @ null).T, pivoting=True, mode='r')[1]
        lead = [seen[p] for p in pivots[:null.shape[1]]]
    hinges = system.hinges().tolist()
    return {e: goal[e] for e in lead + hinges}


def _null_space(jac: np.ndarray, size: int) -> np.ndarray:
    """An orthonormal basis (size, d) of the null space of ``jac`` (m, size): singular
    values up to ``RANK`` of the largest count as zero (as
    :meth:`CoupledPattern.freedom` counts them)."""
    if not jac.size:
        return np.eye(size)
    _, values, vt = np.linalg.svd(jac)
    rank = int(np.sum(values > RANK * values[0])) if values[0] > 0 else 0
    return vt[rank:].T
