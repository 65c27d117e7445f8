"""DStretch: the paper's examples, closed forms, and agreement with an LP."""

import numpy as np
import pytest
import scipy.optimize

from fold_planner import EmptyStretchError, SingleVertexFold
from fold_planner.geometry.spherical import spherical_sum
from conftest import fold_cases, PAPER_DEG, PAPER_TREE


def test_paper_example_interior_point_and_flat_corner(paper_fold):
    s = paper_fold.stretch
    assert s.contains(np.radians([60, 60, 80]))
    assert not s.singular(np.radians([60, 60, 80])).any()
    assert s.contains(np.radians([95, 120, 145])) and s.singular(np.radians([95, 120, 145])).all()
    assert not s.contains(np.radians([96, 120, 145]))
    assert np.allclose(np.degrees(s.ranges), [[35, 95], [20, 120], [55, 145]])


@pytest.mark.parametrize('a0, a1', [(40, 70), (100, 30), (20, 20), (89, 91)])
def test_four_crease_flat_vertex_interval(a0, a1):
    alpha = np.radians([a0, a1, 180 - a0, 180 - a1])
    fold = SingleVertexFold(alpha)
    assert fold.flat_foldable
    lo, hi = fold.stretch.ranges[0]
    a0, a1 = np.radians([a0, a1])
    assert np.isclose(lo, abs(a0 - a1)) and np.isclose(hi, spherical_sum(a0, a1))
    # both triangles are singular at both ends
    assert fold.stretch.singular(np.array([[lo], [hi]])).all()


@pytest.mark.parametrize('fold', fold_cases(seed=3, count=12, n_max=25),
                         ids=lambda f: f'n{f.n}')
def test_ranges_and_matrix_agree_with_highs(fold):
    s = fold.stretch
    a, b = s.matrix
    for d in range(s.dimension):
        for sense, end in ((1, 0), (-1, 1)):
            cost = np.zeros(s.dimension)
            cost[d] = sense
            res = scipy.optimize.linprog(cost, A_ub=a, b_ub=b, bounds=(None, None),
                                         method='highs')
            assert res.status == 0 and abs(res.x[d] - s.ranges[d, end]) < 1e-7
    rng = np.random.default_rng(0)
    points = rng.uniform(0, np.pi, (500, s.dimension))
    by_matrix = np.all(points @ a.T.toarray() <= b + 1e-12, axis=-1)
    assert np.array_equal(by_matrix, s.contains(points, tol=1e-12))
    centre, radius = s.chebyshev_center
    assert s.dimension == 0 or (radius > 0 and s.contains(centre) and not s.singular(centre).any())


def test_empty_stretch_is_reported_clearly():
    with pytest.raises(EmptyStretchError, match='no deformation at all'):
        SingleVertexFold(np.radians([170, 10, 10, 10]))
    assert isinstance(EmptyStretchError('x'), ValueError)


def test_developable_and_flat_foldable_flags():
    assert SingleVertexFold(np.radians(PAPER_DEG), PAPER_TREE).flat_foldable
    fold = SingleVertexFold(np.radians([90, 80, 90, 100]))
    assert fold.developable and fold.flat_foldable
    fold = SingleVertexFold(np.radians([100, 80, 80, 100]))
    assert fold.developable and fold.flat_foldable
    fold = SingleVertexFold(np.radians([100, 100, 100, 60]))
    assert fold.developable and not fold.flat_foldable
    assert not SingleVertexFold(np.radians([60, 60, 60, 60])).developable
