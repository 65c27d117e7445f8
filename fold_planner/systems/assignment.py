"""Mountain / valley / flat assignments of creases and their violations along a path.

Fold angles follow DESIGN.md section 2: ``rho[i]`` in rad, valley positive.
An assignment is one letter per crease: ``M`` (``rho <= 0`` all along),
``V`` (``rho >= 0``), ``F`` (a facet line, ``rho = 0`` always), ``U`` (free).
Whatever the assignment, no crease may pass through the fully folded state
``rho = +-pi``: a path may reach it but not go beyond, where one panel would
have gone through the other.
"""

from dataclasses import dataclass
from typing import Optional, Sequence, Tuple, Union

import numpy as np

from fold_planner.errors import FoldInputError

#: Assignment letters of creases, in the order of FOLD's ``edges_assignment``.
ASSIGNMENTS = 'MVFU'

#: Kinds of :class:`Violation`, in the order they are reported at one point and crease.
KINDS = ('jump', 'through_pi', 'mountain', 'valley', 'flat')

_NAMES = {'M': 'mountain', 'V': 'valley', 'F': 'flat'}
_RULES = {'mountain': 'a mountain crease must stay <= 0',
          'valley': 'a valley crease must stay >= 0',
          'flat': 'a flat (facet) crease must stay at 0',
          'through_pi': 'it passed through the fully folded state (+-180 deg) and one panel '
                        'went through the other'}
_UNSUPPORTED = {'B': 'is a border (B), not a crease',
                'C': 'is a cut (C, FOLD 1.2): cuts are not supported',
                'J': 'is a join (J, FOLD 1.2): joins are not supported'}


@dataclass(frozen=True)
class Violation:
    """The first place where fold angles break the assignment or continuity.

    Attributes
    ----------
    point : int
        Index of the path point (for ``'jump'``: the point after the step).
    crease : int
        Index of the crease.
    kind : str
        One of :data:`KINDS`.
    message : str
        Human-readable explanation naming crease, point, value (deg) and rule.
    """

    point: int
    crease: int
    kind: str
    message: str


def validate_assignment(assignment: Union[None, str, Sequence[str]], n: int) -> str:
    """Check an assignment and return it as an upper-case string of ``n`` letters.

    Parameters
    ----------
    assignment : str or sequence of str or None
        ``'MVFU...'`` or ``['M', 'v', ...]``, case-insensitive; ``None`` means
        every crease is free (``'U' * n``).
    n : int
        Number of creases.

    Returns
    -------
    str
        ``n`` letters from :data:`ASSIGNMENTS`.

    Raises
    ------
    FoldInputError
        Not a string or sequence of one-letter strings, wrong length, or a
        letter outside ``M, V, F, U`` (the message gives its index).
    """
    if assignment is None:
        return 'U' * n
    try:
        letters = list(assignment)
    except TypeError:
        raise FoldInputError(f'assignment: {assignment!r} is neither a string of letters '
                             f'({ASSIGNMENTS}) nor a list of them') from None
    if len(letters) != n:
        raise FoldInputError(f'assignment: expected {n} letters, one per crease, got '
                             f'{len(letters)} ({assignment!r})')
    for k, letter in enumerate(letters):
        if not isinstance(letter, str) or len(letter) != 1:
            raise FoldInputError(f'assignment[{k}] = {letter!r} is not a one-letter string')
        upper = letter.upper()
        if upper in _UNSUPPORTED:
            raise FoldInputError(f'assignment[{k}] = {letter!r} {_UNSUPPORTED[upper]}; use one '
                                 f'of {", ".join(ASSIGNMENTS)}')
        if upper not in ASSIGNMENTS:
            raise FoldInputError(f'assignment[{k}] = {letter!r} is not one of '
                                 f'{", ".join(ASSIGNMENTS)}')
    return ''.join(letters).upper()


def _as_angles(fold_angles) -> np.ndarray:
    """Fold angles as a float array of shape (N, n); a single row (n,) becomes (1, n)."""
    try:
        rho = np.asarray(fold_angles, dtype=float)
    except (TypeError, ValueError):
        raise FoldInputError('fold_angles: not an array of numbers') from None
    if rho.ndim == 1:
        rho = rho[None, :]
    if rho.ndim != 2 or rho.shape[1] == 0:
        raise FoldInputError(f'fold_angles: expected shape (N, n), got {rho.shape}')
    if not np.all(np.isfinite(rho)):
        raise FoldInputError('fold_angles: values must be finite')
    return rho


def _checked(fold_angles, assignment, tol: float) -> Tuple[np.ndarray, str]:
    """Validated fold angles (N, n), assignment letters and tolerance."""
    rho = _as_angles(fold_angles)
    letters = validate_assignment(assignment, rho.shape[1])
    if not (isinstance(tol, (int, float, np.number)) and np.isfinite(tol) and tol >= 0):
        raise FoldInputError(f'tol: {tol!r} must be a finite angle >= 0, rad')
    return rho, letters


def _sign_breaks(rho: np.ndarray, letters: str, tol: float) -> dict:
    """Where each crease breaks its M / V / F rule, one (N, n) bool array per kind."""
    code = np.array(list(letters))
    return {'mountain': (code == 'M') & (rho > tol),
            'valley': (code == 'V') & (rho < -tol),
            'flat': (code == 'F') & (np.abs(rho) > tol)}


def _deg(value: float) -> str:
    return f'{np.degrees(value):+.4g}'


def _message(kind: str, rho: np.ndarray, point: int, crease: int, letter: str,
             max_step: float) -> str:
    """Human explanation of one violation (values in degrees)."""
    head = f'crease {crease} ({letter})'
    value = rho[point, crease]
    if kind == 'jump':
        before = rho[point - 1, crease]
        return (f'{head} jumps by {_deg(value - before)} deg between points {point - 1} and '
                f'{point} (from {_deg(before)} to {_deg(value)} deg), more than the largest '
                f'step {np.degrees(max_step):.4g} deg: the fold angles are not continuous '
                '(unwrap them along the path, or sample it more finely)')
    return f'{head} reaches {_deg(value)} deg at point {point}: {_RULES[kind]}'


def violations(fold_angles, assignment: Union[None, str, Sequence[str]] = None,
               tol: float = 1e-9, max_step: float = np.pi / 2) -> Optional[Violation]:
    """First point of a path where the fold angles break the assignment or the physics.

    Parameters
    ----------
    fold_angles : array_like, shape (N, n) or (n,)
        Fold angles along a path, rad, **unwrapped** (consecutive rows are
        continuous, so a crease that passes through ``+-pi`` shows values
        beyond ``pi`` in magnitude, e.g. with ``np.unwrap(rho, axis=0)``).
    assignment : str or sequence of str or None
        See :func:`validate_assignment`.
    tol : float
        Slack of every rule, rad: ``M`` allows ``rho <= tol``, ``V``
        ``rho >= -tol``, ``F`` ``|rho| <= tol`` and every crease
        ``|rho| <= pi + tol`` (reaching exactly ``+-pi`` is allowed).
    max_step : float
        Largest change of one crease between consecutive points, rad; a larger
        step means the angles were not continuous (kind ``'jump'``).

    Returns
    -------
    Violation or None
        The first violation by point index, then crease index; at one point
        and crease the kinds are tried in the order of :data:`KINDS`.  None
        when the whole path is valid.
    """
    rho, letters = _checked(fold_angles, assignment, tol)
    if not (isinstance(max_step, (int, float, np.number)) and np.isfinite(max_step)
            and max_step > 0):
        raise FoldInputError(f'max_step: {max_step!r} must be a finite angle > 0, rad')
    jump = np.zeros(rho.shape, dtype=bool)
    jump[1:] = np.abs(np.diff(rho, axis=0)) > max_step
    breaks = {'jump': jump, 'through_pi': np.abs(rho) > np.pi + tol}
    breaks.update(_sign_breaks(rho, letters, tol))
    stacked = np.stack([breaks[kind] for kind in KINDS])          # (kinds, N, n)
    anywhere = stacked.any(axis=0)
    if not anywhere.any():
        return None
    point, crease = np.unravel_index(int(np.argmax(anywhere)), anywhere.shape)
    kind = KINDS[int(np.argmax(stacked[:, point, crease]))]
    point, crease = int(point), int(crease)
    return Violation(point, crease, kind,
                     _message(kind, rho, point, crease, letters[crease], max_step))


def respects(fold_angles, assignment: Union[None, str, Sequence[str]] = None,
             tol: float = 1e-9) -> np.ndarray:
    """Which configurations respect the signs of an assignment (a filter for samples).

    Parameters
    ----------
    fold_angles : array_like, shape (N, n) or (n,)
        Fold angles, rad, e.g. ``Deformations.fold_angles`` in ``(-pi, pi]``.
    assignment : str or sequence of str or None
        See :func:`validate_assignment`.
    tol : float
        Slack of the sign rules, rad.

    Returns
    -------
    ndarray of bool, shape (N,)
        True where no ``M`` crease exceeds ``tol``, no ``V`` crease is below
        ``-tol`` and every ``F`` crease is within ``tol`` of 0.  A fully
        folded crease (``|rho| >= pi - tol``) satisfies both ``M`` and ``V``:
        wrapped angles cannot tell ``+pi`` from ``-pi``.  Continuity and
        passing through ``pi`` need a path: see :func:`violations`.
    """
    rho, letters = _checked(fold_angles, assignment, tol)
    breaks = _sign_breaks(rho, letters, tol)
    folded = np.abs(rho) >= np.pi - tol
    bad = (breaks['mountain'] | breaks['valley']) & ~folded | breaks['flat']
    return ~bad.any(axis=1)
