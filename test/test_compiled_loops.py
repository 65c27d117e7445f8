"""The compiled placement of loops against the numpy placement and the points' geometry."""

import numpy as np
import pytest

from fold_planner import PlanarLoop, SpatialLoop
from fold_planner.simplex import kernels, placement
from test_compiled_cone import _random_tree


@pytest.mark.parametrize('cls', [PlanarLoop, SpatialLoop])
@pytest.mark.parametrize('n, tree', [(3, 'fan:0'), (4, 'fan:1'), (7, None), (30, 'fan:5'),
                                     (30, None)])
def test_compiled_loop_placement_equals_numpy_and_the_geometry(cls, n, tree):
    rng = np.random.default_rng(n)
    loop = cls(rng.uniform(0.8, 1.2, n), tree=tree or _random_tree(n, rng))
    assert not kernels.compiled_for(n)
    batch = loop.sample(40, rng=rng)
    values = loop.stretch.lengths(batch.diagonals)
    orient = batch._orientation
    hinges = placement._hinges(loop.tree) if cls is SpatialLoop else None
    ours = kernels.place_loop(loop.tree, values, orient, hinges)
    numpy = placement.place(loop.tree, loop.kind, values, orient)
    assert np.abs(ours - numpy).max() < 1e-10
    assert np.allclose(placement.measure(loop.tree, loop.kind, ours), values, atol=1e-9)
    again = placement.orientations(loop.tree, loop.kind, ours)
    if cls is PlanarLoop:
        assert np.array_equal(again, orient)
    else:
        assert np.allclose(np.angle(np.exp(1j * (again - orient))), 0.0, atol=1e-9)
    single = kernels.place_loop(loop.tree, values[0], orient[0], hinges)
    assert np.allclose(single, ours[0], atol=1e-12)


@pytest.mark.parametrize('cls', [PlanarLoop, SpatialLoop])
def test_large_loops_close_and_round_trip(cls):
    n = kernels.COMPILED_FROM + 30
    rng = np.random.default_rng(5)
    loop = cls(rng.uniform(0.5, 2.0, n))
    batch = loop.sample(10, rng=rng)
    p = batch.points
    assert np.allclose(np.linalg.norm(np.roll(p, -1, axis=-2) - p, axis=-1), loop.lengths,
                       atol=1e-9)
    diagonals, orientation = loop.inverse(p)
    assert np.allclose(diagonals, batch.diagonals, atol=1e-9)
    if cls is PlanarLoop:
        assert np.array_equal(orientation, batch.orientation)
    else:
        assert np.allclose(np.angle(np.exp(1j * (orientation - batch.orientation))), 0.0,
                           atol=1e-7)
