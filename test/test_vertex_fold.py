"""Input validation of the Python API: ValueErrors that name the field."""

import warnings

import numpy as np
import pytest

from fold_planner import FoldInputError, SingleVertexFold
from conftest import PAPER_DEG


@pytest.mark.parametrize('alpha, text', [
    ([1.0, float('nan'), 1.0, 1.0], 'not finite'),
    ([1.0, 1.0], 'n >= 3'),
    ([1.0, -1.0, 1.0], '> 0'),
    ([1.0, 0.0, 1.0, 1.0], '> 0'),
    ([1.0, 4.0, 1.0, 1.0], 'exceeds pi'),
    ([np.pi, 1.0, 1.0, 1.5], 'antipodal'),
    ('abc', 'not a list of numbers'),
    ([[1.0, 1.0, 1.0]], 'flat list'),
])
def test_bad_sector_angles(alpha, text):
    with pytest.raises(FoldInputError, match='sector_angles') as err:
        SingleVertexFold(alpha)
    assert text in str(err.value)


def test_bad_forward_input_names_the_field():
    fold = SingleVertexFold(np.radians(PAPER_DEG))
    with pytest.raises(ValueError, match='diagonals'):
        fold.forward([1.0, 1.0], [1, 1, 1, 1])
    with pytest.raises(ValueError, match='diagonals'):
        fold.forward([np.nan, 1.0, 1.0], [1, 1, 1, 1])
    with pytest.raises(ValueError, match='outside DStretch'):
        fold.forward(np.radians([10, 10, 10]), [1, 1, 1, 1])
    with pytest.raises(ValueError, match='signs'):
        fold.forward(np.radians([60, 90, 90]), [1, 1, 1])
    with pytest.raises(ValueError, match=r'signs\[1\] = 0'):
        fold.forward(np.radians([60, 90, 90]), [1, 0, 1, 1])
    with pytest.raises(ValueError, match='signs'):
        fold.forward(np.radians([[60, 90, 90]] * 2), [1, 1, 1, 1])


def test_batch_forward_matches_single():
    fold = SingleVertexFold(np.radians(PAPER_DEG))
    batch = fold.sample(10, rng=np.random.default_rng(0))
    single = fold.forward(batch.diagonals[3], batch.signs[3])
    assert np.allclose(single.crease_directions, batch.crease_directions[3])
    assert np.allclose(batch[3].fold_angles, single.fold_angles)


@pytest.mark.parametrize('tree', [123, None, [0, 1, 2], [[0, 1, 'a']], [[0, 1, 2.7]]])
def test_bad_tree_values_name_the_field(tree):
    with pytest.raises(FoldInputError, match='tree'):
        SingleVertexFold([1.0, 1.0, 1.0], tree)


def test_bad_rng_inverse_input_and_tiny_panels():
    fold = SingleVertexFold(np.radians(PAPER_DEG))
    with pytest.raises(FoldInputError, match='rng'):
        fold.sample(2, rng='seed')
    assert np.array_equal(fold.sample(3, rng=5).diagonals, fold.sample(3, rng=5).diagonals)
    with pytest.raises(FoldInputError, match='crease_directions'):
        fold.inverse('abc')
    with pytest.raises(FoldInputError, match='atol'):
        fold.inverse(np.eye(3)[[0, 1, 2, 0, 1, 2]], atol=float('nan'))
    with pytest.raises(FoldInputError, match='sector_angles'):
        SingleVertexFold([1e-200, 2, 2.5, 1.5])
    with pytest.raises(FoldInputError, match='one sign vector'):
        fold.sample(2, signs=[[1, 1, 1, 1]])


@pytest.mark.parametrize('signs', [[1], [-1]])
def test_a_sliver_next_to_pi_closes_with_its_snapped_sector_angles(signs):
    """Sum 2 pi - 1e-7 (within rounding: scaled to 2 pi, which the creases then reproduce to
    1e-9 rad, measured with atan2), one sector 1e-7 from pi: the fuzz's near-degenerate case."""
    given = np.array([np.pi - 1e-3 - 1e-16, 1e-3, np.pi - 1e-7])
    fold = SingleVertexFold(given)
    assert fold.developable and abs(fold.closure_snap + 1e-7) < 1e-12
    assert np.allclose(fold.sector_angles, given * 2 * np.pi / given.sum(), atol=1e-15, rtol=0)
    p = fold.forward([], signs).crease_directions
    q = np.roll(p, -1, axis=0)
    sides = np.arctan2(np.linalg.norm(np.cross(p, q), axis=-1), np.sum(p * q, axis=-1))
    assert np.abs(sides - fold.sector_angles).max() < 1e-9
    assert np.abs(np.linalg.norm(p, axis=-1) - 1).max() < 1e-12


@pytest.mark.parametrize('diagonals', [[-6.97e138, 6.0, -3.16e305], [1.0, 1.5, 1.7e308]])
def test_huge_diagonals_are_refused_by_name_without_warnings(diagonals):
    fold = SingleVertexFold(np.radians(PAPER_DEG))
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        with pytest.raises(FoldInputError, match=r'diagonals\[[02]\] = .* outside \[0, pi\]'):
            fold.forward(diagonals, [1, 0, 1, 0])
