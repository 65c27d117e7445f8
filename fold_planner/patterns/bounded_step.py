"""One step of a fold path solved in fold angles with the assignment as bounds, for the
steps where continuation in fixed strata leaves the assignment.

A pattern with many free modes and one driven crease (the waterbomb tessellation, whose
vertices are all super-singular at flat) has creases that are no ear of any tree; in fixed
strata nothing keeps them on their assignment's side, and the least change of the
diagonals can take a mountain through 0.  Such a step is solved again here:

1. the crease angles are predicted from the last two states (at the first step, the
   fold-angle start from a small random fold:
   :func:`~fold_planner.patterns.joint_start.bounded_start`) and corrected by bounded
   least squares on every entry of every vertex's loop product
   (:meth:`~fold_planner.patterns.joint_angles.JointAngleSolver.bounded`: a rotation by pi
   is no closure, the assignment is a bound), first pulled towards the prediction
   (``WEIGHTS``) so that the path stays on its branch, to a closure of ``CLOSE``;
2. every vertex is carried into a chart regular at those angles
   (:func:`~fold_planner.patterns.pattern_charts.charts_at`), its diagonals and signs from
   the panels placed in 3D (a triangle flat there takes the side the motion heads for);
3. the coupled solve in those charts makes the shared creases agree exactly, every vertex
   inside its DStretch, a crease left a hair on the wrong side of its assignment held
   flat (:func:`~fold_planner.patterns.pattern_solve.kept_solve`); where that still leaves
   one on the wrong side, again with the creases the bounded solve left at their bound
   (within ``TOLERANCE`` of 0 on their side) held flat.

The caller checks the state as any other of the path.
"""

from typing import Dict, Optional

import numpy as np

from fold_planner.errors import FoldInputError, GoalUnreachableError
from fold_planner.patterns.coupled import CoupledPattern, PatternState
from fold_planner.patterns.joint_start import bounded_start, polished, solver_of, vertex_start
from fold_planner.patterns.pattern_charts import charts_at
from fold_planner.patterns.pattern_solve import kept_solve, off_assignment
from fold_planner.tolerances import TOLERANCE

#: Weights of the pull towards the prediction in the rounds of a step's bounded least
#: squares (free rounds follow, :func:`~fold_planner.patterns.joint_start.polished`), the
#: trust-region steps of a round, and the closure (largest ``|M - I|`` entry) a step must
#: reach before it is carried into diagonals.
WEIGHTS, EVALUATIONS, CLOSE = (1e-1, 1e-3), 50, 1e-9


def bounded_step(system: CoupledPattern, driven: Dict[int, float], last: PatternState,
                 before: Optional[PatternState], hinges: Dict[int, float],
                 rng: np.random.Generator, ahead: Optional[np.ndarray] = None
                 ) -> Optional[PatternState]:
    """The state after ``last`` with the ``driven`` FOLD edges at their angles (rad), or
    None when the bounded solve does not close or the coupled solve does not converge.

    Parameters
    ----------
    system : CoupledPattern
        The charts of ``last``; the state may be in others.
    driven : dict
        FOLD edge -> rad, creases at interior vertices.
    last, before : PatternState
        The last two states of the path (``before`` None at the first step).
    hinges : dict
        FOLD edge -> rad, the free hinges' angles at the new state.
    rng : numpy.random.Generator
        Signs of triangles flat at the new state and where it heads.
    ahead : ndarray, shape (C,), optional
        rad, the predicted angles of ``pattern.creases`` (else from ``last`` and
        ``before``).
    """
    creases = system.pattern.creases
    here = last.fold_angles[creases]
    try:
        rho = ahead if ahead is not None else bounded_start(system, driven, rng)[0] \
            if before is None else 2 * here - before.fold_angles[creases]
    except GoalUnreachableError:
        return None
    solver = solver_of(system.pattern)
    for weight in WEIGHTS:
        rho = solver.bounded(driven, rho, EVALUATIONS, weight)
    rho, closure = polished(solver, driven, rho)
    if not closure <= CLOSE:
        return None
    charts = charts_at(system, rho)
    try:
        x, signs = vertex_start(charts, rho, closure, rng, ahead=2 * rho - here)
    except FoldInputError:                      # the placed panels miss a sector angle
        return None
    state = _coupled(charts, x, signs, driven, hinges)
    if state is None or off_assignment(charts.pattern, state):
        state = _coupled(charts, x, signs, {**_at_bounds(charts, rho), **driven}, hinges)
    return state


def _coupled(charts: CoupledPattern, x: np.ndarray, signs, driven: Dict[int, float],
             hinges: Dict[int, float]) -> Optional[PatternState]:
    """Step 3 from the diagonals ``x`` and ``signs`` of the placed panels, or None where
    the coupled solve does not reach the tolerance."""
    miss = np.max(np.abs(charts.residual_function(signs, driven)(x)[0]), initial=0.0)
    off = off_assignment(charts.pattern, charts.quick_state(x, signs))
    if miss > charts.floor or off:
        solved, r = kept_solve(charts, x, signs, driven)
        if off or np.max(np.abs(r), initial=0.0) < miss:
            x, miss = solved, np.max(np.abs(r), initial=0.0)
    if not miss <= charts.tolerance:
        return None
    return charts.quick_state(x, signs, hinges)


def _at_bounds(system: CoupledPattern, rho: np.ndarray) -> Dict[int, float]:
    """The M and V creases at interior vertices that the crease angles ``rho`` (C,) leave
    within ``TOLERANCE`` of 0 on their side (on their bound), each held at 0 (FOLD edge ->
    rad)."""
    pattern = system.pattern
    letters = pattern.doc.edges_assignment[pattern.creases]
    side = np.where(letters == 'V', 1.0, np.where(letters == 'M', -1.0, 0.0))
    edges = pattern.creases[(side != 0) & (side * rho <= TOLERANCE)].tolist()
    return {e: 0.0 for e in edges if e in system.seen}
