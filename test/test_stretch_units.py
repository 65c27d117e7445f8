"""DStretch across kinds, sizes and limits: one tolerance means the same thing whatever the
unit (a loop in m or in um, tetrahedra with very unequal radii), limits are honoured by the
uniform sampler and by strata crossings, and are not mistaken for super-singular bounds."""

import numpy as np
import pytest

from fold_planner import PlanarLoop, SingleVertexFold, TetrahedralVertexFold
from fold_planner.errors import FoldInputError, NoPathError
from fold_planner.planning.engine_paths import plan_loop


@pytest.mark.parametrize('unit', [1.0, 1e-6, 1e3])
def test_a_four_bar_answers_the_same_in_every_unit(unit):
    loop = PlanarLoop(unit * np.array([1.0, 3.0, 2.5, 2.2]))
    assert loop.stretch.flippable.tolist() == [True, False]     # (0, 2, 3) is never flat
    start = loop.forward([3.0 * unit], [1, 1])
    with pytest.raises(NoPathError, match='never singular'):
        plan_loop(loop, start, loop.forward([3.0 * unit], [1, -1]))
    _, placed = plan_loop(loop, start, loop.forward([3.5 * unit], [-1, 1]))
    links = np.linalg.norm(np.roll(placed.points, -1, axis=-2) - placed.points, axis=-1)
    assert np.allclose(links / unit, [1.0, 3.0, 2.5, 2.2], atol=1e-9)


def test_uniform_samples_with_a_limit_are_uniform_inside_it():
    loop = PlanarLoop([1.0] * 4, limits=[[0.5, 1.0]])           # d02 in [0.5, 1] of [0, 2]
    x = loop.sample(20_000, method='uniform', rng=np.random.default_rng(3)).diagonals[:, 0]
    assert x.min() >= 0.5 and x.max() <= 1.0
    assert np.mean((x == 0.5) | (x == 1.0)) < 1e-3              # no mass piled on the limits
    # DStretch of [1, 1, 1, 1] is [0, 2] in d02, the density of d02 uniform in DStretch
    assert abs(np.mean(x < 0.75) - 0.5) < 0.02


def test_a_flip_inside_a_short_stroke_is_found():
    # triangle 0 is flat at d02 = 2, inside the stroke; no diagonal is near length 0
    loop = PlanarLoop([1.0, 1.0, 1.2, 1.2], limits=[[1.9995, 2.0]])
    path, placed = plan_loop(loop, loop.forward([1.9997], [1, 1]),
                             loop.forward([1.9997], [-1, 1]))
    assert np.isclose(path.waypoints[1][0], 2.0) and path.waypoint_orientation[1][0] == 0
    assert np.all((placed.diagonals >= 1.9995 - 1e-12) & (placed.diagonals <= 2.0 + 1e-12))


def test_tetrahedra_tolerances_do_not_grow_with_unequal_radii():
    fold = SingleVertexFold(np.radians([80, 100, 90, 90]))
    small = TetrahedralVertexFold(fold, [1.0, 1e-5, 1.0, 1.0])
    even = TetrahedralVertexFold(fold, [1.0, 1.0, 1.0, 1.0])
    beta = np.array([np.radians(120.0)])                        # both triangles regular
    for approach in (small, even):
        d = approach.squared(beta)
        assert not approach.stretch.singular(d).any()
        with pytest.raises(FoldInputError, match='not flat'):
            approach.forward(d, [0, 1])
        outside = approach.squared(np.array([fold.stretch.ranges[0, 0] - 2e-6]))
        assert not approach.stretch.contains(outside).any()
    placed = small.forward(small.squared(beta), [1, 1])
    assert np.allclose(np.linalg.norm(placed.crease_directions, axis=-1), 1.0, atol=1e-12)
    sphere = fold.forward(beta, [1, 1])
    assert np.allclose(placed.fold_angles, sphere.fold_angles, atol=1e-9)


def test_tetrahedra_slacks_are_the_gram_test_and_cayley_menger():
    from fold_planner.geometry import euclidean
    rng = np.random.default_rng(8)
    fold = SingleVertexFold(np.radians([80, 100, 90, 90]))
    approach = TetrahedralVertexFold(fold, [0.7, 1.9, 1.2, 0.4])
    lo, hi = approach.kind.bounds(np.array([4]))
    squared = rng.uniform(lo[0], hi[0], 4000)[:, None]
    slacks = approach.stretch.slacks(squared)                     # (4000, 2, 4)
    r2 = approach.radii ** 2
    for t, (i, j, k) in enumerate(fold.tree.triangles):
        sides = approach.stretch.lengths(squared)[:, fold.tree.triangle_edges[t]]
        args = (r2[i], r2[j], r2[k], sides[:, 0], sides[:, 2], sides[:, 1])
        psd = np.linalg.eigvalsh(euclidean.gram(*args)).min(axis=-1) >= 0
        clear = np.abs(slacks[:, t, 3]) > 1e-9
        assert np.array_equal((slacks[:, t].min(axis=-1) >= 0)[clear], psd[clear])
        cm = euclidean.cayley_menger(*args)
        assert np.allclose(slacks[:, t, 3] * 8 * r2[i] * r2[j] * r2[k], cm, atol=1e-9)
