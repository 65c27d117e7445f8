"""Errors of fold_planner: every one is a :class:`ValueError` whose message names the field
or the reason.

:class:`FoldInputError` is the caller's mistake (a bad value); :class:`PlanningError` is an
outcome of a well-posed request (no path, an unreachable goal).  A bug is neither.
"""

from typing import Any, Sequence


class FoldInputError(ValueError):
    """Bad input: the message names the field and the value."""


class EmptyStretchError(FoldInputError):
    """The fold's DStretch is empty: it has no deformation at all."""


class SuperSingularError(FoldInputError):
    """Shape parameters and signs that do not determine the deformation.

    A diagonal at 0 or pi makes its two creases coincide or oppose: the two halves of the
    vertex on either side of it turn freely about that line, so ``(beta, s)`` of this tree
    stands for a whole circle of deformations (DESIGN.md section 3).
    """


class PlanningError(ValueError):
    """A well-posed planning request without a solution; the message says why."""


class NoPathError(PlanningError):
    """No path joins the start and the goal; the message says why."""


class GoalUnreachableError(PlanningError):
    """No deformation meets the goal (e.g. target fold angles out of reach)."""


class StoppedPathError(NoPathError):
    """A path that stops on its way; the message says where and why.

    Attributes
    ----------
    path : list
        The valid part of the path from its start (every rule of a path kept), its last
        point the furthest configuration reached.
    motion : object or None
        That part timed (e.g. a :class:`~fold_planner.patterns.pattern_motion.
        PatternMotion`), where the planner could time it.
    """

    def __init__(self, message: str, path: Sequence[Any] = (), motion: Any = None) -> None:
        super().__init__(message)
        self.path, self.motion = list(path), motion
