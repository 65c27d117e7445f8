"""Argument parsing shared by the CLI's commands: number lists, signs, fold angles, limits."""

from typing import Dict, List

import numpy as np

from fold_planner.errors import FoldInputError
from fold_planner.planning import planner, timing

_SIGN_WORDS = {'+': 1, '+1': 1, '1': 1, '-': -1, '-1': -1, '0': 0}


def floats(text: str, field: str) -> List[float]:
    """``'1,2.5'`` to a list of floats."""
    try:
        return [float(v) for v in text.split(',') if v.strip()]
    except ValueError:
        raise FoldInputError(f'{field}: {text!r} is not a comma-separated list of numbers') \
            from None


def number(text: str, field: str) -> float:
    """One float, e.g. ``'0.02'``."""
    try:
        return float(text)
    except ValueError:
        raise FoldInputError(f'{field}: {text!r} is not a number') from None


def parse_signs(text: str, flag: str = '--signs') -> List[int]:
    """``'+,-,0'`` or ``'1,-1,0'`` to a list of ints."""
    words = [w.strip() for w in text.split(',') if w.strip()]
    bad = [w for w in words if w not in _SIGN_WORDS]
    if bad:
        raise FoldInputError(f'{flag}: {bad[0]!r} is not one of +, -, 0 (or 1, -1, 0)')
    return [_SIGN_WORDS[w] for w in words]


def signs_text(signs) -> str:
    """Signs as ``'+-0'`` text, one character each."""
    return ''.join({1: '+', -1: '-', 0: '0'}[int(s)] for s in signs)


def parse_fold_angles(text: str, flag: str, degrees: bool) -> Dict[int, float]:
    """``'2:0.5,3:-0.2'`` (crease:angle) to ``{crease: angle in rad}``."""
    targets = {}
    for item in (w.strip() for w in text.split(',') if w.strip()):
        crease, sep, angle = item.partition(':')
        try:
            key, value = int(crease), float(angle)
        except ValueError:
            raise FoldInputError(f'{flag}: {item!r} is not crease:angle, e.g. 2:0.5') from None
        if not sep or key in targets:
            raise FoldInputError(f'{flag}: {item!r} is not crease:angle, or repeats a crease')
        targets[key] = float(np.radians(value)) if degrees else value
    return targets


def _range(bounds) -> str:
    return f'[{bounds[0]:g}, {bounds[1]:g}]'


def add_motion_arguments(parser) -> None:
    """``--max-velocity``, ``--max-acceleration`` and ``--resolution`` of a planning command
    (strings: see :func:`motion_arguments`)."""
    parser.add_argument('--max-velocity', default=str(planner.DEFAULT_MAX_VELOCITY),
                        help='per-crease limit, rad/s in '
                        f'{_range(timing.VELOCITY_RANGE)}: one value or n comma-separated')
    parser.add_argument('--max-acceleration', default=str(planner.DEFAULT_MAX_ACCELERATION),
                        help='per-crease limit, rad/s^2 in '
                        f'{_range(timing.ACCELERATION_RANGE)}: one value or n comma-separated')
    parser.add_argument('--resolution', default=str(timing.RESOLUTION),
                        help='largest fold-angle step between trajectory points, rad in '
                        f'{_range(timing.RESOLUTION_RANGE)}')


def motion_arguments(args) -> Dict[str, object]:
    """``max_velocity``, ``max_acceleration`` and ``resolution`` of the parsed arguments of
    :func:`add_motion_arguments`, as keyword arguments of ``planner.plan``."""
    return {'max_velocity': floats(args.max_velocity, '--max-velocity'),
            'max_acceleration': floats(args.max_acceleration, '--max-acceleration'),
            'resolution': number(args.resolution, '--resolution')}
