"""Forward and inverse kinematics against invariants independent of the implementation."""

import itertools

import numpy as np
import pytest

from fold_planner import SingleVertexFold
from conftest import closure_error, fold_cases, PAPER_DEG, PAPER_TREE, rotation

CASES = fold_cases(seed=7, count=36)


def kabsch_residual(p: np.ndarray, q: np.ndarray) -> float:
    """Smallest max-norm distance between q and a proper rotation of p."""
    u, _, vt = np.linalg.svd(p.T @ q)
    d = np.sign(np.linalg.det(u @ vt))
    r = u @ np.diag([1, 1, d]) @ vt
    return float(np.abs(p @ r - q).max())


@pytest.mark.parametrize('fold', CASES, ids=lambda f: f'n{f.n}-{f.tree.spec[:12]}')
def test_random_folds_satisfy_the_invariants(fold):
    rng = np.random.default_rng(fold.n)
    batch = fold.sample(8, rng=rng)
    p = batch.crease_directions
    assert np.allclose(np.linalg.norm(p, axis=-1), 1.0, atol=1e-12)
    # sector angles reproduced
    sides = np.arccos(np.clip(np.sum(p * np.roll(p, -1, axis=-2), axis=-1), -1, 1))
    assert np.abs(sides - fold.sector_angles).max() < 1e-9
    # diagonals reproduced, signs equal sign(det), |det| equals the spherical volume formula
    tri = p[:, fold.tree.triangles]                     # (8, n-2, 3 vertices, 3)
    det = np.linalg.det(tri)
    assert np.all(np.sign(det) == batch.signs)
    ends = p[:, fold.tree.diagonals]
    diag = np.arccos(np.clip(np.sum(ends[:, :, 0] * ends[:, :, 1], axis=-1), -1, 1))
    assert np.all(np.abs(diag - batch.diagonals) < 1e-8)
    cosines = np.stack([np.sum(tri[..., a, :] * tri[..., b, :], axis=-1)
                        for a, b in ((0, 1), (1, 2), (0, 2))], axis=-1)
    volume = 1 - np.sum(cosines ** 2, axis=-1) + 2 * np.prod(cosines, axis=-1)
    assert np.allclose(det ** 2, volume, atol=1e-12)
    # the base panel is the x-y plane with crease 0 on +x
    assert np.allclose(p[:, 0], [1, 0, 0], atol=1e-12) and np.allclose(p[:, 1, 2], 0, atol=1e-12)
    # inverse round trip, up to rotation
    rot = rotation(np.array([0.6, 0.0, 0.8]), 1.1)
    beta, signs = fold.inverse(p @ rot.T)
    assert np.allclose(beta, batch.diagonals, atol=1e-9) and np.all(signs == batch.signs)
    again = fold.forward(beta, signs).crease_directions
    assert max(kabsch_residual(a, b) for a, b in zip(again, p @ rot.T)) < 1e-9
    # loop closure of developable folds: product of crease rotations is I
    if fold.developable:
        for angles in batch.fold_angles:
            assert closure_error(fold.sector_angles, angles) < 1e-9


def test_paper_flat_deformation_has_zero_fold_angles(paper_fold):
    flat = paper_fold.forward(np.radians([95, 120, 145]), [1, 1, 1, 1])
    assert np.abs(flat.fold_angles).max() < 1e-12
    assert flat.singular_triangles == [0, 1, 2, 3] and np.all(flat.signs == 0)
    assert np.allclose(flat.crease_directions[:, 2], 0.0, atol=1e-12)


def test_paper_query_deformations_are_mirror_images_except_the_centre(paper_fold):
    one = paper_fold.forward(np.radians([60, 60, 80]), [-1, -1, -1, 1])
    two = paper_fold.forward(np.radians([60, 60, 80]), [1, 1, 1, 1])
    assert one.singular_triangles == [] and two.singular_triangles == []
    assert not np.allclose(one.fold_angles, two.fold_angles)
    for d in (one, two):
        assert closure_error(paper_fold.sector_angles, d.fold_angles) < 1e-9


@pytest.mark.parametrize('tree', ['fan:0', 'fan:2', PAPER_TREE])
def test_generic_shape_gives_one_distinct_deformation_per_sign_vector(tree):
    fold = SingleVertexFold(np.radians(PAPER_DEG), tree)
    beta = fold.stretch.chebyshev_center[0]
    signs = np.array(list(itertools.product([-1, 1], repeat=4)))
    batch = fold.forward(np.broadcast_to(beta, (16, 3)), signs)
    gram = np.einsum('bik,bjk->bij', batch.crease_directions, batch.crease_directions)
    dets = np.linalg.det(batch.crease_directions[:, fold.tree.triangles])
    keys = {tuple(np.round(np.concatenate([g.ravel(), np.sign(d)]), 6))
            for g, d in zip(gram, dets)}
    assert len(keys) == 16


def test_shapes_on_faces_report_singular_triangles(paper_fold):
    ranges = paper_fold.stretch.ranges
    # (95, 60, 80): Tri(1,2,3) has sides 30, 65, 95, degenerate
    d = paper_fold.forward(np.radians([95, 60, 80]), [1, 0, -1, 1])
    assert d.singular_triangles == [1] and d.signs.tolist() == [1, 0, -1, 1]
    sides = np.arccos(np.clip(np.sum(d.crease_directions * np.roll(d.crease_directions, -1, 0),
                                     axis=-1), -1, 1))
    assert np.abs(sides - paper_fold.sector_angles).max() < 1e-9
    assert abs(np.linalg.det(d.crease_directions[[1, 2, 3]])) < 1e-9
    low = paper_fold.forward([ranges[0, 0], np.radians(60), np.radians(80)], [1, 1, 1, 1])
    assert 1 in low.singular_triangles


def test_near_singular_shapes_stay_accurate(paper_fold):
    for eps in (1e-4, 1e-7, 1e-10):
        beta = np.radians([95, 60, 80]) - [eps, 0, 0]
        d = paper_fold.forward(beta, [1, 1, -1, 1])
        p = d.crease_directions
        sides = np.arccos(np.clip(np.sum(p * np.roll(p, -1, 0), axis=-1), -1, 1))
        assert np.abs(sides - paper_fold.sector_angles).max() < 1e-9
        assert closure_error(paper_fold.sector_angles, d.fold_angles) < 1e-9


def test_three_crease_vertex_is_rigid_with_two_mirror_deformations():
    fold = SingleVertexFold(np.radians([60, 70, 80]))
    plus = fold.forward([], [1])
    minus = fold.forward([], [-1])
    assert fold.dof == 0 and fold.strata == 2
    assert np.allclose(plus.fold_angles, -minus.fold_angles)
    assert np.allclose(plus.crease_directions * [1, 1, -1], minus.crease_directions)
    assert fold.sample(3, rng=np.random.default_rng(0)).diagonals.shape == (3, 0)


def test_inverse_rejects_poses_that_miss_the_sector_angles(paper_fold):
    p = paper_fold.forward(np.radians([60, 60, 80]), [1, 1, 1, 1]).crease_directions.copy()
    p[2] = [0, 0, 1]
    with pytest.raises(ValueError, match='crease_directions'):
        paper_fold.inverse(p)
    with pytest.raises(ValueError, match='crease_directions'):
        paper_fold.inverse(p[:4])


def test_developable_three_crease_vertex_is_flat_only():
    fold = SingleVertexFold(np.radians([100, 120, 140]))
    d = fold.sample(2, rng=np.random.default_rng(0))
    assert d.singular_triangles == [[0], [0]] and np.abs(d.fold_angles).max() < 1e-12
