"""Paths of the engine's systems: planar and spatial loops, vertex folds by tetrahedra.

Checked from the placed points alone: every point closes the loop with the link lengths,
consecutive points are close, the ends are the start and the goal, signs are those of the
triangles' determinants (0 only where a triangle is flat), tetrahedra stay formable.
"""

import numpy as np
import pytest

from fold_planner import SingleVertexFold
from fold_planner.errors import FoldInputError, NoPathError
from fold_planner.planning.engine_paths import plan_loop, plan_tetrahedra, SPACING_SHARE
from fold_planner.systems.loops import PlanarLoop, SpatialLoop
from fold_planner.systems.vertex_tetrahedra import TetrahedralVertexFold


def _links(points: np.ndarray) -> np.ndarray:
    return np.linalg.norm(np.roll(points, -1, axis=-2) - points, axis=-1)


def _plane_signs(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    p = points[:, triangles]                                   # (m, t, 3, 2)
    u, v = p[..., 1, :] - p[..., 0, :], p[..., 2, :] - p[..., 0, :]
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


@pytest.mark.parametrize('seed', range(6))
def test_planar_paths_close_flip_at_flat_triangles_and_stay_continuous(seed):
    rng = np.random.default_rng(seed)
    trees = ['fan:0', 'fan:3', '0,1,2;2,3,4;4,5,6;0,2,4;0,4,6']
    loop = PlanarLoop(rng.uniform(0.5, 2.0, 7), tree=trees[seed % 3])
    ends = loop.sample(2, rng=rng)
    # the goal in the start's component: triangles that never flat keep their sign
    signs = np.where(loop.stretch.flippable, ends[1].orientation, ends[0].orientation)
    ends = loop.forward(ends.diagonals, np.stack([ends[0].orientation, signs]))
    path, placed = plan_loop(loop, ends[0], ends[1])
    assert len(path.waypoints) - 2 <= np.count_nonzero(signs != ends[0].orientation)
    points = placed.points
    assert np.allclose(_links(points), loop.lengths, atol=1e-9)
    assert np.allclose(points[0], ends[0].points, atol=1e-9)
    assert np.allclose(points[-1], ends[1].points, atol=1e-9)
    jumps = np.linalg.norm(np.diff(points, axis=0), axis=-1).max()
    assert jumps <= SPACING_SHARE * loop.lengths.sum() + 1e-12
    det = _plane_signs(points, loop.tree.triangles)
    given = placed.orientation
    assert np.all((given == 0) | (np.sign(det) == given) | (np.abs(det) < 1e-9))
    assert np.all(np.abs(det[given == 0]) < 1e-7)      # 0 only at flat triangles
    # every crossing waypoint has a flat triangle, and the signs change only there
    for w, o in zip(path.waypoints[1:-1], path.waypoint_orientation[1:-1]):
        assert np.any(o == 0) and np.all(loop.stretch.singular(w)[o == 0])


def test_four_bar_assembly_modes_that_no_motion_joins_are_no_path():
    # triangle (0, 2, 3) is flat only at diagonal 0.3 or 4.7, outside the range [2, 4]
    loop = PlanarLoop([1.0, 3.0, 2.5, 2.2])
    start = loop.forward([3.0], [1, 1])
    goal = loop.forward([3.0], [1, -1])
    with pytest.raises(NoPathError, match='never singular'):
        plan_loop(loop, start, goal)
    # triangle (0, 1, 2) is flat at both ends of the range: it can flip
    path, placed = plan_loop(loop, start, loop.forward([3.5], [-1, 1]))
    assert np.allclose(_links(placed.points), loop.lengths, atol=1e-9)
    assert np.isclose(path.waypoints[1][0], 2.0) or np.isclose(path.waypoints[1][0], 4.0)


@pytest.mark.parametrize('seed', range(4))
def test_spatial_paths_close_and_turn_the_short_way(seed):
    rng = np.random.default_rng(10 + seed)
    loop = SpatialLoop(rng.uniform(0.5, 2.0, 6), tree='fan:1')
    ends = loop.sample(2, rng=rng)
    path, placed = plan_loop(loop, ends[0], ends[1])
    p = placed.points
    assert np.allclose(_links(p), loop.lengths, atol=1e-9)
    assert np.allclose(p[0], ends[0].points, atol=1e-9)
    distances = np.linalg.norm(p[:, :, None] - p[:, None], axis=-1)
    goal = ends[1].points
    assert np.allclose(distances[-1], np.linalg.norm(goal[:, None] - goal[None], axis=-1),
                       atol=1e-9)                         # the goal, up to a rotation
    assert np.linalg.norm(np.diff(p, axis=0), axis=-1).max() <= (
        SPACING_SHARE * loop.lengths.sum() + 1e-12)
    turn = np.angle(np.exp(1j * np.diff(placed.orientation, axis=0)))
    total = np.abs(np.angle(np.exp(1j * (ends[1].orientation - ends[0].orientation))))
    assert np.allclose(np.abs(turn).sum(axis=0), total, atol=1e-9)     # monotone, short way


@pytest.mark.parametrize('seed', range(3))
def test_tetrahedra_paths_keep_every_tetrahedron_and_the_radii(seed):
    rng = np.random.default_rng(20 + seed)
    fold = SingleVertexFold(np.radians([45, 30, 65, 50, 70, 100]), tree='fan:1')
    approach = TetrahedralVertexFold(fold, rng.uniform(0.5, 2.0, 6))
    start = approach.sample(1, rng=rng)[0]
    goal = approach.sample(1, rng=rng, signs=-start.signs)[0]
    path, placed = plan_tetrahedra(approach, start, goal)
    p = placed.points
    assert np.allclose(np.linalg.norm(p, axis=-1), approach.radii, atol=1e-9)
    link = np.sum((np.roll(p, -1, axis=-2) - p) ** 2, axis=-1)
    assert np.allclose(link, approach.stretch.sides, atol=1e-9)
    tri = p[:, fold.tree.triangles]                              # (m, t, 3, 3)
    gram = np.einsum('mtia,mtja->mtij', tri, tri)
    assert np.linalg.eigvalsh(gram).min() >= -1e-9
    assert np.allclose(p[-1], goal.points, atol=1e-9)
    assert len(path.waypoints) >= 2


def test_paths_refuse_ends_of_another_system():
    loop = PlanarLoop([1.0, 1.0, 1.0, 1.0, 1.0])
    other = PlanarLoop([1.0, 1.0, 1.0, 1.0, 1.0])
    a = loop.sample(2, rng=1)
    with pytest.raises(FoldInputError, match='start'):
        plan_loop(loop, other.sample(1, rng=2)[0], a[1])
    with pytest.raises(FoldInputError, match='goal'):
        plan_loop(loop, a[0], a)


def test_spatial_path_from_a_flat_triangle_keeps_one_frame():
    # the start's triangle (0, 1, 2) is flat: a frame fixed by P2 would turn over at once
    loop = SpatialLoop([1.0] * 5)
    start = loop.forward([2.0, 1.0], [0.0, 1.0])
    goal = loop.forward([1.5, 1.2], [0.3, -2.0])
    _, placed = plan_loop(loop, start, goal)
    jumps = np.linalg.norm(np.diff(placed.points, axis=0), axis=-1).max()
    assert jumps <= SPACING_SHARE * 5.0 + 1e-12
    assert np.allclose(_links(placed.points), 1.0, atol=1e-9)
