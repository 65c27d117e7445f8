"""Approach One: a single-vertex fold as a tree of tetrahedra ``(O, P_i, P_j, P_k)``, checked
from the points, and against Approach Two (spherical triangles) coordinate by coordinate."""

import numpy as np
import pytest

from fold_planner import SingleVertexFold
from fold_planner.errors import FoldInputError, SuperSingularError
from fold_planner.geometry.euclidean import cayley_menger
from fold_planner.systems.vertex_tetrahedra import TetrahedralVertexFold
from conftest import fold_cases, random_sector_angles

TOL = 1e-9
FOLDS = fold_cases(seed=21, count=9, n_max=12)


def random_radii(rng: np.random.Generator, n: int) -> np.ndarray:
    return rng.uniform(0.3, 2.5, n)


def law_of_cosines(ri, rk, angle):
    """Squared distance, m^2, of points at ``ri``, ``rk`` from the apex, ``angle`` apart."""
    return ri ** 2 + rk ** 2 - 2 * ri * rk * np.cos(angle)


def spherical_sum(a, b):
    """``a (+) b = min(a + b, 2 pi - (a + b))``: the longest third side, rad (DESIGN.md 3)."""
    return min(a + b, 2 * np.pi - a - b)


def squared_distance(points: np.ndarray, i, k) -> np.ndarray:
    diff = points[..., k, :] - points[..., i, :]
    return np.sum(diff * diff, axis=-1)


def central_angle(points: np.ndarray, i, k) -> np.ndarray:
    """Angle between ``P_i`` and ``P_k`` seen from the apex (atan2 form), rad."""
    p, q = points[..., i, :], points[..., k, :]
    return np.arctan2(np.linalg.norm(np.cross(p, q), axis=-1), np.sum(p * q, axis=-1))


def edge_index(tree, u: int, v: int) -> int:
    """Column of edge ``{u, v}`` in ``(sides, diagonals)``: side ``i`` joins ``i, i + 1``."""
    n = tree.n
    if (u + 1) % n == v:
        return u
    if (v + 1) % n == u:
        return v
    return n + [set(d) for d in tree.diagonals.tolist()].index({u, v})


def tetrahedra_edges(radii, tree, squared: np.ndarray) -> np.ndarray:
    """Per tree triangle ``(i, j, k)`` the six squared edges ``O i, O j, O k, ij, ik, jk`` of
    its tetrahedron (..., n - 2, 6), m^2, from the loop's squared lengths ``squared``
    (..., 2 n - 3: the sides, then the diagonals)."""
    corners = tree.triangles
    cols = np.array([[edge_index(tree, int(t[a]), int(t[b])) for a, b in ((0, 1), (0, 2), (1, 2))]
                     for t in corners])
    apex = np.broadcast_to(radii[corners] ** 2, squared.shape[:-1] + corners.shape)
    return np.concatenate([apex, squared[..., cols]], axis=-1)


def gram_of(edges: np.ndarray) -> np.ndarray:
    """Gram matrices of ``O P_i, O P_j, O P_k`` from :func:`tetrahedra_edges` (..., 3, 3)."""
    oi, oj, ok, ij, ik, jk = np.moveaxis(edges, -1, 0)
    rows = [[oi, (oi + oj - ij) / 2, (oi + ok - ik) / 2],
            [(oi + oj - ij) / 2, oj, (oj + ok - jk) / 2],
            [(oi + ok - ik) / 2, (oj + ok - jk) / 2, ok]]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def my_fold_angles(directions: np.ndarray) -> np.ndarray:
    """Right-handed turn about ``P_i`` carrying ``P_{i-1} x P_i`` to ``P_i x P_{i+1}`` (..., n)."""
    before, after = np.roll(directions, 1, axis=-2), np.roll(directions, -1, axis=-2)
    a, b = np.cross(before, directions), np.cross(directions, after)
    u = directions / np.linalg.norm(directions, axis=-1, keepdims=True)
    return np.arctan2(np.sum(u * np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))


def check_tetrahedra(tet: TetrahedralVertexFold, d) -> None:
    """Radii, links, diagonals, tetrahedra, signs and fold angles, all from ``d.points``."""
    fold, r = tet.fold, tet.radii
    p, n = d.points, fold.n
    assert np.abs(np.linalg.norm(p, axis=-1) - r).max() < TOL
    assert np.abs(p - r[:, None] * d.crease_directions).max() < TOL
    sides = squared_distance(p, np.arange(n), (np.arange(n) + 1) % n)
    assert np.abs(sides - law_of_cosines(r, np.roll(r, -1), fold.sector_angles)).max() < TOL
    i, k = fold.tree.diagonals.T
    assert np.abs(squared_distance(p, i, k) - d.squared_diagonals).max(initial=0) < TOL
    assert np.abs(law_of_cosines(r[i], r[k], d.diagonals)
                  - d.squared_diagonals).max(initial=0) < TOL
    assert np.abs(central_angle(p, i, k) - d.diagonals).max(initial=0) < 1e-7
    edges = tetrahedra_edges(r, fold.tree, np.concatenate([sides, d.squared_diagonals], -1))
    assert np.linalg.eigvalsh(gram_of(edges)).min() >= -TOL
    assert cayley_menger(*np.moveaxis(edges, -1, 0)).min() >= -TOL * r.max() ** 6
    det = np.linalg.det(p[..., fold.tree.triangles, :])
    signs = d.signs
    assert np.array_equal(np.sign(det)[signs != 0], signs[signs != 0])
    assert np.abs(np.angle(np.exp(1j * (my_fold_angles(p) - d.fold_angles)))).max() < TOL


def approaches(fold: SingleVertexFold, rng: np.random.Generator) -> TetrahedralVertexFold:
    return TetrahedralVertexFold(fold, random_radii(rng, fold.n))


# ---------------------------------------------------------------- boundary and degenerate


def test_three_creases_are_one_tetrahedron():
    fold = SingleVertexFold([1.0, 1.2, 1.4])
    tet = TetrahedralVertexFold(fold, [1.0, 2.0, 3.0])
    assert tet.stretch.ranges.shape == (0, 2)
    for method in ('fast', 'uniform'):
        check_tetrahedra(tet, tet.sample(4, method, rng=3))
    up, down = (tet.forward([], [s]) for s in (1, -1))
    check_tetrahedra(tet, up)
    assert np.linalg.det(up.points) > 0 > np.linalg.det(down.points)
    assert np.allclose(up.crease_directions, fold.forward([], [1]).crease_directions, atol=TOL)
    with pytest.raises(FoldInputError, match='signs'):
        tet.forward([], [0])                          # the tetrahedron is not flat


def test_ninety_degree_vertex_reaches_both_super_singular_ends():
    rng = np.random.default_rng(22)
    for spec in ('fan:0', 'fan:1'):
        fold = SingleVertexFold(np.full(4, np.pi / 2), spec)
        assert np.allclose(fold.stretch.ranges, [[0.0, np.pi]])
        for _ in range(20):
            tet = approaches(fold, rng)
            i, k = fold.tree.diagonals[0]
            r_i, r_k = tet.radii[i], tet.radii[k]
            assert np.allclose(tet.stretch.ranges, [[(r_i - r_k) ** 2, (r_i + r_k) ** 2]])
            for end in (*tet.stretch.ranges[0], (r_i - r_k) ** 2, (r_i + r_k) ** 2,
                        law_of_cosines(r_i, r_k, 1e-9), law_of_cosines(r_i, r_k, np.pi - 1e-9)):
                with pytest.raises(SuperSingularError, match='coincide or are opposite'):
                    tet.forward([end], [1, 1])
            for beta in (1e-4, np.pi / 3, np.pi - 1e-4):       # regular: placed to 1e-9
                check_tetrahedra(tet, tet.forward([law_of_cosines(r_i, r_k, beta)], [1, -1]))


@pytest.mark.parametrize('a0, a1', [(40, 70), (100, 30), (20, 20), (89, 91)])
def test_flat_foldable_four_crease_interval_in_squared_lengths(a0, a1):
    a0, a1 = np.radians([a0, a1])
    fold = SingleVertexFold([a0, a1, np.pi - a0, np.pi - a1])
    tet = TetrahedralVertexFold(fold, [0.7, 1.9, 1.3, 0.4])
    ends = np.array([abs(a0 - a1), spherical_sum(a0, a1)])
    assert np.allclose(tet.stretch.ranges[0], law_of_cosines(0.7, 1.3, ends), rtol=0, atol=TOL)
    for beta, squared in zip(ends, tet.stretch.ranges[0]):
        if min(beta, np.pi - beta) < 1e-6:            # creases 0 and 2 coincide or oppose
            with pytest.raises(SuperSingularError):
                tet.forward([squared], [0, 0])
            continue
        flat = tet.forward([squared], [0, 0])         # both tetrahedra flat: signs 0 accepted
        check_tetrahedra(tet, flat)
        assert np.abs(np.linalg.det(flat.points[fold.tree.triangles])).max() < 1e-9
        # the top end is the flat state, the bottom end fully folded (every |rho| = pi)
        want = 0.0 if squared == tet.stretch.ranges[0, 1] else np.pi
        assert np.allclose(np.abs(my_fold_angles(flat.points)), want, atol=1e-6)
    with pytest.raises(FoldInputError, match='not flat'):
        tet.forward([np.mean(tet.stretch.ranges)], [0, 1])


def test_a_flat_tetrahedron_takes_sign_zero_only_when_flat():
    rng = np.random.default_rng(23)
    for k in range(12):
        a = random_sector_angles(rng, 4, developable=k % 2 == 0)
        fold = SingleVertexFold(a, 'fan:0')             # triangles (0,1,2), (0,2,3)
        tet = approaches(fold, rng)
        # triangle (0,1,2) is flat where beta is |a0 - a1| or a0 (+) a1, (0,2,3) likewise
        own = np.array([[abs(a[0] - a[1]), spherical_sum(a[0], a[1])],
                        [abs(a[2] - a[3]), spherical_sum(a[2], a[3])]])
        ends = [own[:, 0].max(), own[:, 1].min()]
        r = tet.radii
        assert np.allclose(tet.stretch.ranges[0], law_of_cosines(r[0], r[2], np.array(ends)),
                           rtol=0, atol=TOL)
        for beta, squared in zip(ends, tet.stretch.ranges[0]):
            flat = np.abs(own - beta).min(axis=-1) < 1e-12
            sides = law_of_cosines(r, np.roll(r, -1), a)
            edges = tetrahedra_edges(r, fold.tree, np.r_[sides, squared])
            assert np.array_equal(np.abs(np.linalg.det(gram_of(edges))) < 1e-9, flat)
            placed = tet.forward([squared], np.where(flat, 0, 1))
            check_tetrahedra(tet, placed)
            assert np.array_equal(placed.signs == 0, flat)
            if not flat.all():
                with pytest.raises(FoldInputError, match='not flat'):
                    tet.forward([squared], np.where(flat, 1, 0))
        assert fold.developable == flat.all()            # the flat state at the top end


# ---------------------------------------------------------------- samples and the two approaches


@pytest.mark.parametrize('fold', FOLDS, ids=lambda f: f'n{f.n}')
def test_samples_form_every_tetrahedron(fold):
    rng = np.random.default_rng(fold.n)
    tet = approaches(fold, rng)
    for method in ('fast', 'uniform'):
        samples = tet.sample(20, method, rng)
        check_tetrahedra(tet, samples)
        assert np.all(np.abs(samples.signs) == 1)
        turn = np.linalg.qr(rng.normal(size=(3, 3)))[0]           # about the apex
        squared, signs = tet.inverse(samples.points @ turn.T)
        assert np.abs(squared - samples.squared_diagonals).max(initial=0) < TOL
        assert np.array_equal(signs, samples.signs * np.sign(np.linalg.det(turn)))


@pytest.mark.parametrize('fold', FOLDS, ids=lambda f: f'n{f.n}')
def test_the_two_approaches_agree_coordinate_by_coordinate(fold):
    rng = np.random.default_rng(100 + fold.n)
    tet = approaches(fold, rng)
    i, k = fold.tree.diagonals.T
    r = tet.radii
    # spherical samples placed by tetrahedra
    spherical = fold.sample(20, 'fast', rng)
    squared = tet.squared(spherical.diagonals)
    assert np.abs(squared - law_of_cosines(r[i], r[k], spherical.diagonals)).max(initial=0) < TOL
    placed = tet.forward(squared, spherical.signs)
    check_tetrahedra(tet, placed)
    assert np.abs(placed.crease_directions - spherical.crease_directions).max() < TOL
    assert np.abs(placed.fold_angles - spherical.fold_angles).max() < TOL
    # tetrahedral samples placed on the sphere
    cone = tet.sample(20, 'uniform', rng)
    beta = tet.angles(cone.squared_diagonals)
    assert np.abs(beta - central_angle(cone.points, i, k)).max(initial=0) < 1e-7
    again = fold.forward(beta, cone.signs)
    assert np.abs(again.crease_directions - cone.crease_directions).max() < TOL
    assert np.abs(again.fold_angles - cone.fold_angles).max() < TOL
    # the same ranges, and squared / angles invert each other
    ranges = fold.stretch.ranges.T
    assert np.abs(tet.squared(ranges) - tet.stretch.ranges.T).max(initial=0) < TOL
    assert np.abs(tet.angles(tet.stretch.ranges.T) - ranges).max(initial=0) < 1e-7
    grid = np.linspace(0.01, np.pi - 0.01, 50)[:, None].repeat(fold.n - 3, axis=1)
    assert np.abs(tet.angles(tet.squared(grid)) - grid).max(initial=0) < TOL
    lo, hi = (r[i] - r[k]) ** 2, (r[i] + r[k]) ** 2
    box = lo + np.linspace(0, 1, 50)[:, None] * (hi - lo)
    assert np.abs(tet.squared(tet.angles(box)) - box).max(initial=0) < TOL


def test_midpoints_in_squared_lengths_are_deformations():
    rng = np.random.default_rng(24)
    for fold in FOLDS[3:]:
        tet = approaches(fold, rng)
        a, b = tet.sample(30, 'fast', rng), tet.sample(30, 'uniform', rng)
        middle = 0.5 * (a.squared_diagonals + b.squared_diagonals)
        assert tet.stretch.contains(middle).all()
        placed = tet.forward(middle, a.signs)
        check_tetrahedra(tet, placed)


def test_the_spectrahedron_is_not_a_polytope():
    """Five creases, fan:0, D = (D02, D03): the middle tetrahedron (O, 0, 2, 3) bounds
    DStretch from above by det G = 0, a conic in D.  A polytope's boundary is piecewise
    straight (three close points of one edge are collinear); this one bends everywhere."""
    fold = SingleVertexFold(np.radians([70, 80, 60, 75, 75]), 'fan:0')
    tet = TetrahedralVertexFold(fold, [1.0, 1.3, 0.8, 1.1, 0.9])
    r = tet.radii
    middle = fold.tree.triangle_of(0, 2, 3)
    side = law_of_cosines(r[2], r[3], fold.sector_angles[2])
    y_hi = tet.stretch.ranges[1, 1]

    def formable(x, y):
        edges = np.array([r[0] ** 2, r[2] ** 2, r[3] ** 2, x, y, side])
        return np.linalg.eigvalsh(gram_of(edges)).min() >= 0

    boundary = []
    for beta in np.radians(np.linspace(30, 80, 6)):     # beta02 + 60 deg < a3 + a4 = 150 deg
        x = law_of_cosines(r[0], r[2], beta)
        down, up = law_of_cosines(r[0], r[3], beta), y_hi   # largest D03 that forms it
        assert formable(x, down) and not formable(x, up)
        for _ in range(60):
            y = 0.5 * (down + up)
            down, up = (y, up) if formable(x, y) else (down, y)
        boundary.append([x, down])
    boundary = np.array(boundary)
    assert tet.stretch.contains(boundary).all()
    assert tet.stretch.singular(boundary)[:, middle].all()
    # not collinear: each point is off the chord of its neighbours, on the inner side
    for a, b, c in zip(boundary, boundary[1:], boundary[2:]):
        u, v = c - a, b - a
        assert u[0] * v[1] - u[1] * v[0] > 1e-3 * np.linalg.norm(u) * np.linalg.norm(v)


# ---------------------------------------------------------------- bad inputs


def test_bad_inputs_name_their_field():
    fold = SingleVertexFold(np.radians([70, 80, 60, 75, 75]), 'fan:0')
    for radii in ([1.0] * 4, [1.0, 1.0, 0.0, 1.0, 1.0], [1.0, -2.0, 1.0, 1.0, 1.0],
                  [1.0, np.nan, 1.0, 1.0, 1.0], [[1.0] * 5]):
        with pytest.raises(FoldInputError, match='radii'):
            TetrahedralVertexFold(fold, radii)
    tet = TetrahedralVertexFold(fold, [1.0, 1.3, 0.8, 1.1, 0.9])
    inside = np.mean(tet.stretch.ranges, axis=-1)
    with pytest.raises(FoldInputError, match='outside DStretch'):
        tet.forward([tet.stretch.ranges[0, 1] + 0.01, inside[1]], [1, 1, 1])
    with pytest.raises(FoldInputError, match='squared_diagonals'):
        tet.forward([inside[0]], [1, 1, 1])
    with pytest.raises(FoldInputError, match='signs'):
        tet.forward(inside, [1, 1])
    with pytest.raises(FoldInputError, match='signs'):
        tet.forward(inside, [1, 2, 1])
    with pytest.raises(FoldInputError, match="method: 'lp' is not one of fast, uniform"):
        tet.sample(3, 'lp')
    points = tet.sample(1, rng=0).points[0]
    for bad in (points[:4], points[:, :2], points * 1.01):
        with pytest.raises(FoldInputError, match='points'):
            tet.inverse(bad)
