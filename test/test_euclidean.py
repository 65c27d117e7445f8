"""Euclidean triangles and tetrahedra checked against points whose geometry is known."""

import numpy as np
import pytest

from fold_planner.errors import FoldInputError
from fold_planner.geometry.euclidean import (apex_angle, apex_cosine, cayley_menger, dihedral,
                                             gram, gram_slacks, hinge_place, place_in_plane,
                                             place_in_space, plane_orientation,
                                             tetrahedron_volume, third_side_interval,
                                             triangle_slacks)

N = 400


def dist(p, q):
    return np.linalg.norm(np.asarray(p) - np.asarray(q), axis=-1)


def det_rows(*rows):
    """``np.linalg.det`` of the matrix whose rows are the given vectors (batched)."""
    return np.linalg.det(np.stack(rows, axis=-2))


def tetra_squares(p):
    """The six squared edge lengths of tetrahedra ``p`` (shape (..., 4, 3)), in API order."""
    return [dist(p[..., i, :], p[..., j, :]) ** 2
            for i, j in ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))]


def rotation(rng):
    q, r = np.linalg.qr(rng.standard_normal((3, 3)))
    q = q * np.sign(np.diag(r))
    return q if np.linalg.det(q) > 0 else -q


# ---------------------------------------------------------------- degenerate cases first


def test_degenerate_placements_are_finite():
    zero2, zero3 = np.zeros(2), np.zeros(3)
    c = place_in_plane(zero2, zero2, 0.0, 2.0, 2.0, 1)
    assert np.allclose(c, [2.0, 0.0])   # A == B: the fixed +x direction
    # coincident O, A, B and collinear O, A, B with a real C: finite, distances kept
    assert np.all(np.isfinite(place_in_space(zero3, zero3, zero3, 1.0, 1.0, 1.0, 1)))
    o, a, b = zero3, np.array([1.0, 0, 0]), np.array([3.0, 0, 0])
    truth = np.array([0.4, -0.7, 1.1])
    sq = [dist(truth, p) ** 2 for p in (o, a, b)]
    for sign in (-1, 0, 1):
        c = place_in_space(o, a, b, *sq, sign)
        assert np.allclose([dist(c, p) ** 2 for p in (o, a, b)], sq, atol=1e-12)
        assert abs(det_rows(a - o, b - o, c - o)) < 1e-12
    # X on the hinge line, A == B: finite, and dihedral of a degenerate input is 0
    x_on_line = np.array([2.0, 0, 0])
    c = hinge_place(zero3, a, x_on_line, 0.8, 0.6, 1.0)
    assert np.all(np.isfinite(c))
    assert np.isclose(dist(c, zero3), 0.8) and np.isclose(dist(c, a), 0.6)
    assert dihedral(zero3, a, x_on_line, c) == 0.0
    assert dihedral(zero3, a, c, x_on_line) == 0.0
    assert np.all(np.isfinite(hinge_place(zero3, zero3, truth, 1.0, 1.0, 0.5)))
    assert np.isfinite(dihedral(zero3, zero3, truth, a))


def test_apex_of_degenerate_and_singular_triangles():
    assert apex_angle(3.0, 0.0, 3.0) == 0.0 and apex_angle(3.0, 3.0, 0.0) == 0.0
    assert apex_angle(5.0, 0.0, 3.0) == 0.0 and apex_cosine(0.0, 0.0, 0.0) == 1.0
    assert apex_angle(1.0, 3.0, 2.0) == 0.0 and apex_cosine(5.0, 3.0, 2.0) == -1.0
    assert apex_angle(5.0, 3.0, 2.0) == np.pi
    # sides that form no triangle: the clipped law of cosines
    assert apex_cosine(7.0, 3.0, 2.0) == -1.0 and apex_cosine(0.5, 3.0, 2.0) == 1.0


def test_rounded_singular_triangle_is_placed_on_the_line():
    a, b = np.array([0.3, -0.2]), np.array([1.3, -0.2])
    c = place_in_plane(a, b, 1.0, 0.4, 0.6 * (1 - 1e-15), 1)   # slack -6e-16
    assert np.all(np.isfinite(c)) and c[1] == -0.2


def test_bad_sign_is_refused():
    with pytest.raises(FoldInputError, match='sign'):
        place_in_plane(np.zeros(2), np.ones(2), 1.4, 1.0, 1.0, 2)
    with pytest.raises(FoldInputError, match='sign'):
        place_in_space(np.zeros(3), np.eye(3)[0], np.eye(3)[1], 1.0, 1.0, 1.0, [1, 0.5])


# ---------------------------------------------------------------- triangles


def test_triangle_slacks_of_point_triangles():
    rng = np.random.default_rng(10)
    a, b, c = rng.uniform(-1, 1, (3, N, 2))
    s = triangle_slacks(dist(b, c), dist(a, c), dist(a, b))
    assert s.shape == (N, 3) and np.all(s > 0)
    t = rng.uniform(0, 1, N)[:, None]
    on_line = triangle_slacks(dist(b, a + t * (b - a)), dist(a, a + t * (b - a)), dist(a, b))
    assert np.allclose(on_line.min(axis=-1), 0.0, atol=1e-14)
    assert np.allclose(triangle_slacks(1.0, 1.0, 3.0), [3.0, 3.0, -1.0])


def test_third_side_interval_matches_brute_force():
    rng = np.random.default_rng(11)
    grid = np.linspace(0, 1, 81)
    for _ in range(100):
        lo1, hi1 = np.sort(rng.uniform(0, 2, 2))
        lo2, hi2 = np.sort(rng.uniform(0, 2, 2))
        y = (lo1 + grid * (hi1 - lo1))[:, None, None]
        z = (lo2 + grid * (hi2 - lo2))[None, :, None]
        lo, hi = third_side_interval(lo1, hi1, lo2, hi2)
        step = (hi1 - lo1 + hi2 - lo2) / 80 + 1e-12
        assert np.abs(y - z).min() - step <= lo <= np.abs(y - z).min() + 1e-12
        assert np.isclose(hi, (y + z).max())
        # every value of [lo, hi] is a third side of some grid pair (up to a step): connected
        t = np.linspace(lo, hi, 60)[None, None, :]
        met = (np.abs(y - z) - step <= t) & (t <= y + z + step)
        assert np.all(met.any(axis=(0, 1)))


def test_apex_angle_matches_point_angles_and_3_4_5():
    rng = np.random.default_rng(12)
    a, b, c = rng.uniform(-1, 1, (3, N, 3))
    u, v = b - a, c - a
    truth = np.arccos(np.clip(np.sum(u * v, -1) / (dist(b, a) * dist(c, a)), -1, 1))
    assert np.allclose(apex_angle(dist(b, c), dist(a, b), dist(a, c)), truth, atol=1e-9)
    assert np.allclose(apex_cosine(dist(b, c), dist(a, b), dist(a, c)), np.cos(truth))
    assert np.isclose(apex_angle(5.0, 3.0, 4.0), np.pi / 2)
    assert np.isclose(apex_cosine(3.0, 4.0, 5.0), 0.8)
    assert np.isclose(apex_cosine(4.0, 3.0, 5.0), 0.6)


def test_place_in_plane_3_4_5():
    for sign in (-1, 1):
        c = place_in_plane([1.0, 2.0], [5.0, 2.0], 4.0, 3.0, 5.0, sign)
        assert np.allclose(c, [1.0, 2.0 + 3.0 * sign])
        c = place_in_plane([1.0, 2.0], [5.0, 2.0], 4.0, 5.0, 3.0, sign)
        assert np.allclose(c, [5.0, 2.0 + 3.0 * sign])


def test_place_in_plane_reproduces_point_triangles():
    rng = np.random.default_rng(13)
    a, b, truth = rng.uniform(-2, 2, (3, N, 2))
    sides = dist(a, b), dist(a, truth), dist(b, truth)
    det = np.linalg.det(np.stack([b - a, truth - a], axis=-2))
    assert np.allclose(plane_orientation(a, b, truth), det)
    assert np.allclose(place_in_plane(a, b, *sides, np.sign(det)), truth, atol=1e-9)
    for sign in (-1, 1):
        c = place_in_plane(a, b, *sides, np.full(N, sign))
        assert np.allclose(dist(a, c), sides[1], atol=1e-9)
        assert np.allclose(dist(b, c), sides[2], atol=1e-9)
        assert np.all(np.sign(np.linalg.det(np.stack([b - a, c - a], axis=-2))) == sign)
    # sign 0 on a regular triangle: the foot of the altitude from C on the line AB
    u = (b - a) / sides[0][:, None]
    foot = a + np.sum((truth - a) * u, axis=-1, keepdims=True) * u
    assert np.allclose(place_in_plane(a, b, *sides, 0), foot, atol=1e-9)


def test_place_in_plane_broadcasts():
    rng = np.random.default_rng(14)
    a = rng.uniform(-1, 1, (4, 5, 2))
    b = a + np.array([1.0, 0.0])
    assert place_in_plane(a, b, 1.0, 0.8, 0.7, 1).shape == (4, 5, 2)
    assert place_in_plane(np.zeros(2), np.array([1.0, 0]), 1.0, 0.8, np.full((4, 5), 0.7),
                          -1).shape == (4, 5, 2)


# ---------------------------------------------------------------- trilateration and hinges


def test_place_in_space_reproduces_point_tetrahedra():
    rng = np.random.default_rng(20)
    o, a, b, truth = rng.uniform(-1, 1, (4, N, 3))
    sq = [dist(truth, p) ** 2 for p in (o, a, b)]
    orient = np.sign(det_rows(a - o, b - o, truth - o))
    assert np.allclose(place_in_space(o, a, b, *sq, orient), truth, atol=1e-9)
    for sign in (-1, 1):
        c = place_in_space(o, a, b, *sq, sign)
        assert np.allclose([dist(c, p) for p in (o, a, b)], np.sqrt(sq), atol=1e-9)
        assert np.all(np.sign(det_rows(a - o, b - o, c - o)) == sign)
    # coplanar truth with sign 0 is reproduced; sign 0 always gives a point in the plane
    flat = o + rng.uniform(-1, 1, (N, 1)) * (a - o) + rng.uniform(-1, 1, (N, 1)) * (b - o)
    sq_flat = [dist(flat, p) ** 2 for p in (o, a, b)]
    assert np.allclose(place_in_space(o, a, b, *sq_flat, 0), flat, atol=1e-9)
    normal = np.cross(a - o, b - o)
    normal /= np.linalg.norm(normal, axis=-1, keepdims=True)
    foot = truth - np.sum((truth - o) * normal, axis=-1, keepdims=True) * normal
    assert np.allclose(place_in_space(o, a, b, *sq, 0), foot, atol=1e-9)


def test_dihedral_of_known_configurations():
    rng = np.random.default_rng(21)
    phi = np.concatenate([[0.0, np.pi, -np.pi + 1e-9, np.pi / 2], rng.uniform(-np.pi, np.pi, N)])
    h = rng.uniform(-1, 2, (2, phi.size))
    # axis +z, X at angle 0 and C at angle phi about it, then a rigid motion
    a = np.zeros((phi.size, 3))
    b = np.tile([0.0, 0.0, 1.5], (phi.size, 1))
    x = np.stack([np.full(phi.size, 0.7), np.zeros(phi.size), h[0]], -1)
    c = np.stack([1.3 * np.cos(phi), 1.3 * np.sin(phi), h[1]], -1)
    rot, shift = rotation(rng), rng.uniform(-1, 1, 3)
    got = dihedral(*(p @ rot.T + shift for p in (a, b, x, c)))
    assert np.all((got > -np.pi) & (got <= np.pi))
    assert np.allclose(np.angle(np.exp(1j * (got - phi))), 0.0, atol=1e-9)
    # the lower end of the range is open: -pi by rounding is reported as pi
    assert dihedral(np.zeros(3), np.array([0, 0, 1.0]), np.array([1.0, 0, 0]),
                    np.array([-1.0, -1e-300, 0])) == np.pi


def test_hinge_round_trip():
    rng = np.random.default_rng(22)
    phi = np.concatenate([[0.0, np.pi, -np.pi + 1e-9, -np.pi / 2], rng.uniform(-np.pi, np.pi, N)])
    a, b, x = rng.uniform(-1, 1, (3, phi.size, 3))
    ab = dist(a, b)
    ac = rng.uniform(0.1, 2.0, phi.size)
    bc = rng.uniform(np.abs(ab - ac), ab + ac)
    c = hinge_place(a, b, x, ac, bc, phi)
    assert np.allclose(dist(a, c), ac, atol=1e-9) and np.allclose(dist(b, c), bc, atol=1e-9)
    assert np.allclose(np.angle(np.exp(1j * (dihedral(a, b, x, c) - phi))), 0.0, atol=1e-9)
    # 0 and pi are coplanar: same side of AB at 0, opposite sides (a quadrilateral) at pi
    side = np.sum(np.cross(b - a, x - a) * np.cross(b - a, c - a), axis=-1)
    volume = det_rows(b - a, x - a, c - a)
    assert np.allclose(volume[:2], 0.0, atol=1e-12)
    assert side[0] > 0 and side[1] < 0
    assert np.isclose(abs(dihedral(a[1], b[1], x[1], c[1])), np.pi)


# ---------------------------------------------------------------- tetrahedra


def test_gram_of_points_is_the_dot_product_matrix():
    rng = np.random.default_rng(30)
    p = rng.uniform(-1, 1, (N, 4, 3))
    edges = p[:, 1:] - p[:, :1]
    g = gram(*tetra_squares(p))
    assert g.shape == (N, 3, 3)
    assert np.allclose(g, edges @ np.swapaxes(edges, -1, -2), atol=1e-12)
    slacks = gram_slacks(*tetra_squares(p))
    assert slacks.shape == (N, 3) and np.all(slacks[:, 0] >= 0)
    assert np.all(np.diff(slacks, axis=-1) >= 0)


def test_gram_slacks_of_coplanar_and_impossible_tetrahedra():
    rng = np.random.default_rng(31)
    p = rng.uniform(-1, 1, (N, 4, 3))
    p[:, :, 2] = 0.0
    coplanar = gram_slacks(*tetra_squares(p))
    assert np.allclose(coplanar[:, 0], 0.0, atol=1e-12) and np.all(coplanar[:, 1] > 0)
    assert np.allclose(cayley_menger(*tetra_squares(p)), 0.0, atol=1e-11)
    # apex 0 at 0.1 from the vertices of an equilateral base of side 1: G = 0.5 I - 0.49 J
    impossible = (0.01, 0.01, 0.01, 1.0, 1.0, 1.0)
    assert np.allclose(gram_slacks(*impossible), [-0.97, 0.5, 0.5])
    assert cayley_menger(*impossible) < 0


def test_cayley_menger_volume_and_gram():
    rng = np.random.default_rng(32)
    p = rng.uniform(-1, 1, (N, 4, 3))
    volume = det_rows(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], p[:, 3] - p[:, 0]) / 6
    assert np.allclose(tetrahedron_volume(p[:, 0], p[:, 1], p[:, 2], p[:, 3]), volume)
    assert np.isclose(tetrahedron_volume(np.zeros(3), *np.eye(3)), 1 / 6)
    sq = tetra_squares(p)
    assert np.allclose(cayley_menger(*sq), 288 * volume ** 2, atol=1e-12)
    assert np.allclose(cayley_menger(*sq), 8 * np.linalg.det(gram(*sq)), atol=1e-12)
    # CM = 8 det G is an identity: it holds for any squared lengths, realisable or not
    arbitrary = rng.uniform(0, 2, (6, N))
    assert np.allclose(cayley_menger(*arbitrary), 8 * np.linalg.det(gram(*arbitrary)))


def test_cayley_menger_sign_decides_given_one_real_face():
    rng = np.random.default_rng(33)
    sq = rng.uniform(0, 1, (6, 20000))
    cm, smallest = cayley_menger(*sq), gram_slacks(*sq)[:, 0]
    face = np.min(triangle_slacks(*np.sqrt(sq[[0, 1, 3]])), axis=-1) >= 0   # face (0, 1, 2)
    clear = np.abs(cm) > 1e-9
    assert np.all((cm >= 0)[face & clear] == (smallest >= 0)[face & clear])
    # without a real face CM > 0 does not mean a tetrahedron
    assert np.any((cm > 1e-9) & (smallest < -1e-9) & ~face)
