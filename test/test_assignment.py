"""Mountain / valley / flat assignments and their violations along paths."""

import numpy as np
import pytest

from fold_planner import FoldInputError, SingleVertexFold
from fold_planner.systems.assignment import (ASSIGNMENTS, KINDS, respects, validate_assignment,
                                             Violation, violations)

DEG = np.pi / 180


def test_validate_assignment_accepts_strings_lists_and_none():
    assert ASSIGNMENTS == 'MVFU'
    assert validate_assignment('MVfu', 4) == 'MVFU'
    assert validate_assignment(['m', 'V', 'F', 'u'], 4) == 'MVFU'
    assert validate_assignment(('M',) * 3, 3) == 'MMM'
    assert validate_assignment(None, 5) == 'UUUUU'


@pytest.mark.parametrize('assignment, text', [
    ('MVB', r'assignment\[2\] = .B. is a border \(B\), not a crease'),
    ('mc', r'assignment\[1\] = .c. is a cut .*not supported'),
    ('JM', r'assignment\[0\] = .J. is a join .*not supported'),
    ('MVX', r'assignment\[2\] = .X. is not one of M, V, F, U'),
    (['M', 'VV', 'F'], r'assignment\[1\] = .VV. is not a one-letter string'),
    (['M', 1, 'F'], r'assignment\[1\] = 1 is not a one-letter string'),
    ('MV', 'assignment: expected 3 letters'),
    ('MVFU', 'assignment: expected 3 letters'),
    (7, 'assignment: 7 is neither'),
])
def test_validate_assignment_errors(assignment, text):
    with pytest.raises(FoldInputError, match=text):
        validate_assignment(assignment, 2 if assignment in ('mc', 'JM') else 3)


def _path(n=4, points=6):
    return np.zeros((points, n))


@pytest.mark.parametrize('letter, value, kind, text', [
    ('M', 12.5 * DEG, 'mountain', 'crease 2 (M) reaches +12.5 deg at point 3: a mountain '
                                  'crease must stay <= 0'),
    ('V', -5 * DEG, 'valley', 'crease 2 (V) reaches -5 deg at point 3: a valley crease must '
                              'stay >= 0'),
    ('F', 0.25 * DEG, 'flat', 'crease 2 (F) reaches +0.25 deg at point 3: a flat (facet) '
                              'crease must stay at 0'),
    ('F', -0.25 * DEG, 'flat', 'reaches -0.25 deg'),
    ('U', -190 * DEG, 'through_pi', 'crease 2 (U) reaches -190 deg at point 3: it passed '
                                    'through the fully folded state'),
])
def test_every_kind(letter, value, kind, text):
    rho = _path()
    rho[3:, 2] = value
    if kind == 'through_pi':
        rho[:3, 2] = value * np.array([0.4, 0.7, 0.9])          # no jump on the way
    found = violations(rho, 'UU' + letter + 'U')
    assert found == Violation(3, 2, kind, found.message)
    assert text in found.message
    assert kind in KINDS


def test_jump():
    rho = _path()
    rho[:, 1] = [0.0, 0.1, 0.2, 0.2 + np.pi / 2 + 1e-3, 1.8, 1.9]
    found = violations(rho)
    assert (found.point, found.crease, found.kind) == (3, 1, 'jump')
    assert 'between points 2 and 3' in found.message and 'not continuous' in found.message
    assert violations(rho, max_step=np.pi / 2 + 0.01) is None
    assert violations(rho, max_step=0.05).point == 1


def test_through_pi_on_unwrapped_angles():
    rho = _path(3, 5)
    rho[:, 0] = [2.8, 2.9, 3.0, 3.2, 3.3]      # passes pi between points 2 and 3
    found = violations(rho, 'VUU')
    assert (found.point, found.crease, found.kind) == (3, 0, 'through_pi')
    assert '+183.3 deg' in found.message
    # the wrapped version of the same motion looks like a jump instead
    wrapped = np.angle(np.exp(1j * rho))
    assert violations(wrapped, 'UUU').kind == 'jump'


def test_tolerances_at_zero_and_pi():
    n = 6
    rho = np.zeros((3, n))
    assert violations(rho, 'MVFUMV') is None                  # exactly 0 is every rule's limit
    rho[1] = [1e-10, -1e-10, 1e-10, np.pi, -np.pi, np.pi]     # within tol, exactly +-pi
    rho[2] = [-np.pi, np.pi, -1e-10, np.pi + 1e-10, -np.pi - 1e-10, np.pi]
    check = (lambda **kw: violations(rho, 'MVFUUV', max_step=7.0, **kw))   # no jump test
    assert check() is None
    assert check(tol=0.0).kind == 'mountain'
    rho[2, 3] = np.pi + 2e-9
    assert (check().point, check().crease, check().kind) == (2, 3, 'through_pi')
    rho[1, 2] = -2e-9
    assert check().kind == 'flat'


def test_first_violation_is_earliest_point_then_crease_then_kind():
    rho = np.zeros((5, 4))
    rho[4, 0] = 0.1                 # later point, lower crease
    rho[2, 3] = 0.1                 # M breaks at point 2
    rho[2, 1] = -0.1                # V breaks at point 2, lower crease: first
    found = violations(rho, 'MVUM')
    assert (found.point, found.crease, found.kind) == (2, 1, 'valley')
    rho[2, 1] = 0.0
    assert violations(rho, 'MVUM').crease == 3
    # at one point and crease: jump before through_pi before the sign rules
    rho = np.array([[0.0, 0.0, 0.0], [3.3, 0.0, 0.0]])
    assert violations(rho, 'MUU').kind == 'jump'
    assert violations(rho, 'MUU', max_step=4.0).kind == 'through_pi'
    rho[1, 0] = 1.0
    assert violations(rho, 'MUU').kind == 'mountain'


def test_single_configuration_and_bad_input():
    assert violations([0.0, 0.1, -0.1], 'UVM') is None
    assert violations([0.0, 0.1, -0.1], 'UMV').crease == 1
    with pytest.raises(FoldInputError, match='fold_angles'):
        violations([[0.0, np.nan]])
    with pytest.raises(FoldInputError, match='fold_angles'):
        violations(np.zeros((2, 2, 2)))
    with pytest.raises(FoldInputError, match='assignment'):
        violations(np.zeros((2, 3)), 'MV')
    with pytest.raises(FoldInputError, match='tol'):
        violations(np.zeros((2, 3)), tol=-1.0)
    with pytest.raises(FoldInputError, match='max_step'):
        violations(np.zeros((2, 3)), max_step=0.0)
    with pytest.raises(FoldInputError, match='tol'):
        respects(np.zeros((2, 3)), tol='x')


def test_respects_filters_per_point():
    rho = np.array([[-0.1, 0.2, 0.0, 3.0],
                    [0.1, 0.2, 0.0, -3.0],        # M positive
                    [-0.1, -0.2, 0.0, 0.0],       # V negative
                    [-0.1, 0.2, 1e-3, 0.0],       # F not flat
                    [np.pi, -np.pi, 0.0, 1.0],    # fully folded: +pi and -pi are one state
                    [-0.1, 0.2, 1e-10, 0.0]])
    assert respects(rho, 'MVFU').tolist() == [True, False, False, False, True, True]
    assert respects(rho).all()
    assert respects(rho[0], 'MVFU').shape == (1,)


def test_a_degree_four_motion_against_its_assignment():
    fold = SingleVertexFold(np.radians([70, 100, 110, 80]))
    beta = np.radians(np.linspace(170, 30, 400))[:-1, None]     # flat -> nearly folded
    path = fold.forward(beta, np.ones((len(beta), 2), dtype=int))
    rho = np.unwrap(path.fold_angles, axis=0)
    signs = np.sign(rho[-1])                                    # crease 0 M, the others V
    assert signs.tolist() == [-1, 1, 1, 1]
    assert violations(rho, 'MVVV') is None
    assert respects(rho, 'MVVV').all()
    found = violations(rho, 'VVVV')
    assert (found.crease, found.kind) == (0, 'valley')
    assert found.point == int(np.argmax(rho[:, 0] < -1e-9))
    assert not respects(rho, 'VVVV')[found.point:].any()
