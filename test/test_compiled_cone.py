"""The compiled placement of Approach One's tetrahedra against the numpy trilateration,
and against the points' own geometry (radii, squared links and diagonals, signs)."""

import numpy as np
import pytest

from fold_planner import SingleVertexFold, TetrahedralVertexFold
from fold_planner.simplex import compiled_cone, kernels, placement


def _numpy_place(approach, values, signs):
    """placement.place's numpy trilateration (below COMPILED_FROM creases)."""
    assert not kernels.compiled_for(approach.fold.n)
    return placement.place(approach.fold.tree, approach.kind, values, signs)


@pytest.mark.parametrize('n, tree', [(4, 'fan:0'), (6, 'fan:2'), (9, None), (40, 'fan:7'),
                                     (40, None)])
def test_compiled_cone_placement_equals_numpy_and_the_geometry(n, tree):
    rng = np.random.default_rng(n)
    alpha = rng.uniform(0.5, 1.5, n)
    alpha *= 2 * np.pi / alpha.sum()
    if np.max(alpha) >= np.pi:
        alpha = np.full(n, 2 * np.pi / n)
    fold = SingleVertexFold(alpha, tree=tree or _random_tree(n, rng))
    approach = TetrahedralVertexFold(fold, rng.uniform(0.3, 3.0, n))
    batch = approach.sample(50, rng=rng)
    values = approach.stretch.lengths(batch.squared_diagonals)
    ours = compiled_cone.place_cone(kernels.tree_arrays(fold.tree), approach.radii, values,
                                    batch.signs)
    assert np.abs(ours - _numpy_place(approach, values, batch.signs)).max() < 1e-10
    assert np.allclose(np.linalg.norm(ours, axis=-1), approach.radii, atol=1e-9)
    ends = fold.tree.edge_ends
    squared = np.sum((ours[:, ends[:, 1]] - ours[:, ends[:, 0]]) ** 2, axis=-1)
    assert np.allclose(squared, values, atol=1e-9)
    det = np.linalg.det(ours[:, fold.tree.triangles])
    assert np.array_equal(np.sign(det), batch.signs)
    single = compiled_cone.place_cone(kernels.tree_arrays(fold.tree), approach.radii,
                                      values[0], batch.signs[0])
    assert np.allclose(single, ours[0], atol=1e-12)


def _random_tree(n: int, rng) -> str:
    """A random triangulation of the n-gon: ears cut in a random order."""
    ring, triangles = list(range(n)), []
    while len(ring) > 3:
        k = int(rng.integers(len(ring)))
        triangles.append(sorted((ring[k - 1], ring[k], ring[(k + 1) % len(ring)])))
        ring.pop(k)
    triangles.append(sorted(ring))
    return ';'.join(','.join(map(str, t)) for t in triangles)


def test_large_folds_place_tetrahedra_compiled_and_agree_with_the_sphere():
    n = kernels.COMPILED_FROM + 20
    fold = SingleVertexFold(np.full(n, 2 * np.pi / n))
    approach = TetrahedralVertexFold(fold, np.linspace(0.5, 2.0, n))
    batch = approach.sample(20, rng=np.random.default_rng(1))
    sphere = fold.forward(batch.diagonals, batch.signs)
    assert np.abs(sphere.crease_directions - batch.crease_directions).max() < 1e-9
