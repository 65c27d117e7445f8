"""Errors of fold_planner: every one is a :class:`ValueError` naming the offending field."""


class FoldInputError(ValueError):
    """Bad input: the message names the field and the value."""


class EmptyStretchError(FoldInputError):
    """The fold's DStretch is empty: it has no deformation at all."""


class NoPathError(FoldInputError):
    """No path joins the start and the goal; the message says why."""


class GoalUnreachableError(FoldInputError):
    """No deformation meets the goal (e.g. target fold angles out of reach)."""
