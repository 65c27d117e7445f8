"""Random valid configurations of a crease pattern with many vertices.

A pattern whose shared creases are all exact couplings is drawn with no equation solving
(:class:`~fold_planner.patterns.exact_forest.ExactForest`: every vertex in its DStretch,
the shared ears in closed form), at a uniform fraction of the exact path from flat to an
exact draw (far from flat, most strata penetrate), for the first ``EXACT_SHARE`` of the
draws.  Otherwise, and after those, each draw picks a crease at an interior vertex and a
fold angle for it on the side of its assignment (uniform in ``(0, MAX_DRAW)`` rad in size),
and solves the pattern for it
(:func:`~fold_planner.patterns.pattern_solve.solve_pattern`); hinges between boundary
vertices get a random angle of their own.  A draw is kept only when it keeps the assignment
at every crease and no two faces penetrate.  The draws are valid, not uniform over the
configuration space.
"""

from typing import List, Optional

import numpy as np

from fold_planner import budget
from fold_planner.errors import FoldInputError, PlanningError
from fold_planner.patterns.coupled import CoupledPattern, PatternState
from fold_planner.patterns.crease_pattern import CreasePattern
from fold_planner.patterns.exact_forest import ExactForest, exact_forest
from fold_planner.patterns.pattern_path import checked
from fold_planner.patterns.pattern_solve import off_assignment, solve_pattern
from fold_planner.tolerances import IK_TOLERANCE

#: Largest fold angle drawn for the driven crease, rad.
MAX_DRAW = 0.9 * np.pi
#: Draws per requested sample before giving up.
DRAWS = 8
#: Share of the draws of an all-exact pattern made with no equation solving; the solver's
#: draws take over after them (random exact points rarely keep a full M/V assignment).
EXACT_SHARE = 0.5
#: Most samples of one call.
MAX_SAMPLES = 1000


def _side(letter: str, rng: np.random.Generator) -> float:
    return -1.0 if letter == 'M' else 1.0 if letter == 'V' else float(rng.choice([-1, 1]))


def sample_pattern(pattern: CreasePattern, count: int, rng=None,
                   tolerance: float = IK_TOLERANCE) -> List[PatternState]:
    """Up to ``count`` valid configurations (fewer when ``DRAWS`` draws per sample do not
    find them); ``rng`` seeds the draws; ``tolerance`` (rad) as in :class:`CoupledPattern`.

    Raises
    ------
    FoldInputError
        ``count`` outside 1 .. ``MAX_SAMPLES``.
    """
    if not 1 <= count <= MAX_SAMPLES:
        raise FoldInputError(f'--count: {count} must be in [1, {MAX_SAMPLES}]')
    rng = np.random.default_rng(rng)
    system = CoupledPattern(pattern, tolerance)
    letters = pattern.doc.edges_assignment
    forest = exact_forest(system)
    out: List[PatternState] = []
    for attempt in range(count * DRAWS):
        if len(out) == count:
            break
        budget.check()
        hinges = {int(e): _side(letters[e], rng) * rng.uniform(0.0, MAX_DRAW)
                  for e in system.hinges()}
        exact = forest if attempt < EXACT_SHARE * count * DRAWS else None
        state = _draw(system, exact, rng, hinges)
        if state is not None and state.coupling_residual <= system.tolerance \
                and not off_assignment(pattern, state) and not checked(system, [state]):
            out.append(state)
    return out


def _draw(system: CoupledPattern, forest: Optional[ExactForest], rng: np.random.Generator,
          hinges: dict) -> Optional[PatternState]:
    """One draw: exact from ``forest`` (an all-exact pattern), else one crease driven and
    the pattern solved for it (None when that fails)."""
    if not system.seen:
        return system.state(np.zeros(0), [], hinges)
    if forest is not None:
        found = forest.draw(rng)
        if found is None:
            return None
        x = forest.segment(forest.flat, found[0],
                           rng.random(1))[0]
        return system.state(x, found[1], hinges)
    letters = system.pattern.doc.edges_assignment
    e = int(rng.choice(sorted(system.seen)))
    try:
        solved = solve_pattern(system, {e: _side(letters[e], rng)
                                        * rng.uniform(0.0, MAX_DRAW)}, rng, tries=2)
    except PlanningError:
        return None
    return solved.system.state(solved.stacked, solved.signs, hinges)
