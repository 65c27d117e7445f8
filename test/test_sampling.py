"""Samplers: validity, interiority, given signs and the uniform law."""

import numpy as np
import pytest
import scipy.stats

from fold_planner import SingleVertexFold
from fold_planner.simplex import sampling
from conftest import fold_cases, PAPER_DEG

CASES = fold_cases(seed=11, count=15)


@pytest.mark.parametrize('method', ['fast', 'uniform', 'lp'])
@pytest.mark.parametrize('fold', CASES, ids=lambda f: f'n{f.n}')
def test_samples_lie_in_dstretch(fold, method):
    count = 5 if method == 'lp' else 300
    batch = fold.sample(count, method=method, rng=np.random.default_rng(fold.n))
    assert batch.diagonals.shape == (count, fold.n - 3)
    assert batch.signs.shape == (count, fold.n - 2)
    assert np.all(fold.stretch.contains(batch.diagonals))
    if method != 'lp' and fold.n > 3:
        assert not np.any(fold.stretch.singular(batch.diagonals, tol=1e-7))


@pytest.mark.parametrize('count', [1, 5, 3000])
def test_fast_sampler_routes_agree_on_validity(count):
    rng = np.random.default_rng(5)
    alpha = rng.uniform(0.3, 1.0, 200)
    fold = SingleVertexFold(alpha * 2 * np.pi / alpha.sum())
    batch = fold.sample(count, rng=rng)
    assert np.all(fold.stretch.contains(batch.diagonals))
    # singular by the library's tolerance (1e-9 rad): a deep tree's draws come within 1e-7
    # of a face about once in 3000 samples of 200 creases (the law pinches towards faces)
    assert not np.any(fold.stretch.singular(batch.diagonals))


def test_given_signs_are_used_and_seeds_repeat():
    fold = SingleVertexFold(np.radians(PAPER_DEG))
    a = fold.sample(50, rng=np.random.default_rng(3), signs=[1, -1, -1, 1])
    b = fold.sample(50, rng=np.random.default_rng(3), signs=[1, -1, -1, 1])
    assert np.all(a.signs == [1, -1, -1, 1]) and np.array_equal(a.diagonals, b.diagonals)
    assert np.all(np.sign(np.linalg.det(a.crease_directions[:, fold.tree.triangles]))
                  == [1, -1, -1, 1])
    random = fold.sample(200, rng=np.random.default_rng(4))
    assert set(np.unique(random.signs)) == {-1, 1}


def test_uniform_sampler_matches_rejection_sampling():
    """Rejection from the bounding box is exactly uniform: compare the moments."""
    fold = SingleVertexFold(np.radians(PAPER_DEG))
    rng = np.random.default_rng(9)
    ranges = fold.stretch.ranges
    box = ranges[:, 0] + rng.random((400_000, 3)) * (ranges[:, 1] - ranges[:, 0])
    exact = box[fold.stretch.contains(box)]
    draws = fold.sample(20_000, method='uniform', rng=rng).diagonals
    assert np.allclose(draws.mean(0), exact.mean(0), atol=0.02)
    assert np.allclose(draws.std(0), exact.std(0), atol=0.02)


@pytest.mark.parametrize('kwargs, field', [
    ({'count': 0}, 'count'), ({'count': 2.5}, 'count'), ({'count': True}, 'count'),
    ({'method': 'mcmc'}, 'method'), ({'signs': [1, 1]}, 'signs'),
    ({'signs': [1, 0, 1, 1]}, 'signs'), ({'signs': [1, 2, 1, 1]}, 'signs'),
])
def test_bad_sample_arguments_name_the_field(kwargs, field):
    fold = SingleVertexFold(np.radians(PAPER_DEG))
    with pytest.raises(ValueError, match=field):
        fold.sample(**{'count': 1, **kwargs})


@pytest.mark.parametrize('method', ['fast', 'uniform'])
def test_every_chunk_of_a_large_batch_has_the_same_distribution(method):
    """A batch worked in chunks (here 2500 + 400 rows of a 40-crease fan) is one sample:
    its first and last chunk agree (two-sample KS; a route chosen per chunk gave p ~ 1e-50)."""
    n = 40
    alpha = np.full(n, 2 * np.pi / n) * np.linspace(0.7, 1.3, n)
    fold = SingleVertexFold(alpha * (2 * np.pi / alpha.sum()), 'fan:0')
    step = sampling.CHUNK_WORK // n
    count = step + 400
    draws = np.stack([fold.sample(count, method=method, rng=s).diagonals for s in range(10)])
    for k in (5, 20):
        assert scipy.stats.ks_2samp(draws[:, :step, k].ravel(),
                                    draws[:, step:, k].ravel()).pvalue > 1e-3
