"""Planar and spatial loops: every deformation checked from its points, closed forms of
4- and 5-bars (Grashof), exact ranges against an LP on hand-built triangle inequalities."""

import itertools

import numpy as np
import pytest
import scipy.optimize

from fold_planner.errors import EmptyStretchError, FoldInputError, SuperSingularError
from fold_planner.systems.loops import PlanarLoop, SpatialLoop
from conftest import random_tree

LOOPS = (PlanarLoop, SpatialLoop)
METHODS = ('fast', 'uniform', 'lp')
COUNT = {'fast': 30, 'uniform': 30, 'lp': 8}          # samples per call: lp is one LP each
TOL = 1e-9


def closable(rng: np.random.Generator, n: int) -> np.ndarray:
    """Link lengths, m, whose longest is at least 0.05 m short of the others together."""
    while True:
        lengths = rng.uniform(0.3, 1.5, n)
        if 2 * lengths.max() < lengths.sum() - 0.05:
            return lengths


def some_tree(rng: np.random.Generator, n: int, k: int) -> str:
    return [f'fan:{int(rng.integers(n))}', random_tree(rng, n)][k % 2]


def distance(points: np.ndarray, i, j) -> np.ndarray:
    return np.linalg.norm(points[..., j, :] - points[..., i, :], axis=-1)


def wrap(angle: np.ndarray) -> np.ndarray:
    return np.angle(np.exp(1j * angle))


def my_dihedrals(tree, points: np.ndarray) -> np.ndarray:
    """Per diagonal ``(i, k)`` the right-handed turn about ``P_k - P_i`` from the third point
    of its first triangle to that of its second, by atan2 (..., n - 3), rad."""
    out = []
    for (i, k), tris in zip(tree.diagonals, tree.diagonal_triangles):
        x1, x2 = (int(np.setdiff1d(tree.triangles[t], (i, k))[0]) for t in tris)
        u = points[..., k, :] - points[..., i, :]
        u /= np.linalg.norm(u, axis=-1, keepdims=True)
        p, q = (points[..., x, :] - points[..., i, :] for x in (x1, x2))
        p, q = (v - np.sum(v * u, axis=-1, keepdims=True) * u for v in (p, q))
        turn = np.arctan2(np.sum(u * np.cross(p, q), axis=-1), np.sum(p * q, axis=-1))
        flat = np.minimum(*(np.linalg.norm(v, axis=-1) for v in (p, q))) < TOL
        out.append(np.where(flat, 0.0, turn))             # no plane: 0 by convention
    return np.stack(out, axis=-1) if out else np.empty(points.shape[:-2] + (0,))


def check_deformations(loop, deformations) -> None:
    """Links, closure, diagonals, triangles and orientation data, all from the points."""
    p, n = deformations.points, loop.n
    links = distance(p, np.arange(n), (np.arange(n) + 1) % n)     # link n - 1 closes
    assert np.abs(links - loop.lengths).max() < TOL
    assert np.abs(p[..., 0, :]).max() < TOL and np.abs(p[..., 1, 1:]).max() < TOL
    i, k = loop.tree.diagonals.T
    assert np.abs(distance(p, i, k) - deformations.diagonals).max(initial=0) < TOL
    a, b, c = loop.tree.triangles.T
    sides = np.stack([distance(p, a, b), distance(p, b, c), distance(p, a, c)], axis=-1)
    assert np.all(2 * sides.max(axis=-1) <= sides.sum(axis=-1) + TOL)
    if p.shape[-1] == 2:                                 # sign(det[P_j - P_i, P_k - P_i])
        u, v = p[..., b, :] - p[..., a, :], p[..., c, :] - p[..., a, :]
        signs = np.sign(u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0])
        given = deformations.orientation
        assert np.array_equal(signs[given != 0], given[given != 0])
    else:
        miss = wrap(my_dihedrals(loop.tree, p) - deformations.orientation)
        assert np.abs(miss).max(initial=0) < TOL


def assert_rigidly_equal(p: np.ndarray, q: np.ndarray) -> None:
    """Same pairwise distances, and one proper rotation and translation carries p onto q."""
    d_p, d_q = (np.linalg.norm(x[:, None] - x[None], axis=-1) for x in (p, q))
    assert np.abs(d_p - d_q).max() < 1e-8
    pc, qc = p - p.mean(axis=0), q - q.mean(axis=0)
    u, _, vt = np.linalg.svd(pc.T @ qc)
    flip = np.eye(len(u))
    flip[-1, -1] = np.sign(np.linalg.det(u @ vt))
    assert np.abs(pc @ (u @ flip @ vt) - qc).max() < 1e-8


# ---------------------------------------------------------------- boundary and degenerate


@pytest.mark.parametrize('cls', LOOPS)
def test_three_links_are_a_rigid_triangle(cls):
    loop = cls([2.0, 1.5, 1.0])
    assert loop.ranges.shape == (0, 2) and loop.dimension == 0
    for method in METHODS:
        samples = loop.sample(4, method, rng=1)
        assert samples.diagonals.shape == (4, 0)
        check_deformations(loop, samples)
    width = 1 if cls is PlanarLoop else 0
    one = loop.forward([], [1] * width)
    check_deformations(loop, one)
    assert np.isclose(abs(one.points[2, 1]), np.sqrt(1.0 - 0.6875 ** 2))   # law of cosines
    if cls is PlanarLoop:
        assert np.allclose(loop.forward([], [-1]).points[2], one.points[2] * [1, -1])
        with pytest.raises(FoldInputError, match='signs'):
            loop.forward([], [0])


@pytest.mark.parametrize('cls', LOOPS)
@pytest.mark.parametrize('lengths', [[2, 1, 1], [3, 1, 1, 1], [2, 1, 0.5, 0.5],
                                     [3, 1, 1, 0.5, 0.5], [1, 1.5, 1, 0.5, 0.5, 1, 5.5]])
def test_a_loop_that_closes_only_flat_is_one_singular_deformation(cls, lengths):
    lengths = np.asarray(lengths, dtype=float)
    loop = cls(lengths)
    assert np.all(loop.ranges[:, 0] == loop.ranges[:, 1])
    for method in METHODS:
        samples = loop.sample(3, method, rng=2)
        check_deformations(loop, samples)
        assert samples.singular.all()
        p = samples.points
        assert np.abs(p[..., 1:]).max() < TOL                   # all on the x axis
        x, orientation = loop.inverse(p)
        assert np.allclose(x, samples.diagonals)
        assert np.all(orientation == 0) and np.all(samples.orientation == 0)   # read as given
        assert np.allclose(loop.forward(x, orientation).points, p, atol=TOL)
    for scale, excess in ((1.0, 1e-6), (0.05, 5e-10)):   # 5e-10 m: 2e-9 of the longest link
        wrong = lengths * scale
        wrong[np.argmax(wrong)] += excess
        with pytest.raises(EmptyStretchError, match='cannot close'):
            cls(wrong)


@pytest.mark.parametrize('cls', LOOPS)
def test_a_diagonal_of_length_zero_is_super_singular(cls):
    loop = cls([1.0, 1.0, 2.0, 2.0], 'fan:0')           # a kite: joints 0 and 2 can meet
    assert np.allclose(loop.ranges, [[0.0, 2.0]])
    width = 2 if cls is PlanarLoop else 1
    for x in (0.0, 1e-12):
        with pytest.raises(SuperSingularError, match='length 0'):
            loop.forward([x], [1] * width)
    check_deformations(loop, loop.forward([1e-3], [1] * width))


def test_spatial_collinear_chain_between_two_triangles_is_super_singular():
    loop = SpatialLoop([1.0, 1.0, 1.0, 1.0, 1.5], 'fan:0')   # triangles 012, 023, 034
    # P3 on the line P0 P2 (d03 = d02 + L2): 023 is collinear, and 034 turns about that
    # line against 012 with no dihedral of the tree to tell how far
    x4 = (2.25 - 1.0 + 4.0) / 4.0                            # |P4| = 1.5, |P4 - P3| = 1
    ring = np.sqrt(2.25 - x4 ** 2)
    poses = [np.array([[0, 0, 0], [0.5, np.sqrt(0.75), 0], [1, 0, 0], [2, 0, 0],
                       [x4, ring * np.cos(phi), ring * np.sin(phi)]]) for phi in (0.5, 2.0)]
    read = [loop.inverse(p) for p in poses]
    assert np.allclose(read[0][0], [1.0, 2.0]) and np.allclose(read[0][1], 0.0)
    assert np.allclose(read[1][0], read[0][0]) and np.allclose(read[1][1], read[0][1])
    assert abs(distance(poses[0], 1, 4) - distance(poses[1], 1, 4)) > 0.1   # not one pose
    for dihedrals in (read[0][1], [0.5, 1.0]):
        with pytest.raises(SuperSingularError, match='collinear'):
            loop.forward(read[0][0], dihedrals)
    # collinear ears beside one triangle only: the deformation is determined
    one = loop.forward([2.0, 2.5], [0.5, 1.0])
    assert one.singular.tolist() == [True, False, True]
    assert_rigidly_equal(loop.forward(*loop.inverse(one.points)).points, one.points)


@pytest.mark.parametrize('cls', LOOPS)
def test_bad_inputs_name_their_field(cls):
    with pytest.raises(EmptyStretchError, match='lengths'):
        cls([3.0, 1.0, 1.0])
    five = [1.0] * 5
    calls = [('lengths', cls, (v,)) for v in ([1, -1, 1, 1], [1, np.nan, 1, 1], [1, 1],
                                              [[1, 1], [1, 1]], 'abc')]
    calls += [('tree', cls, (five, t)) for t in ('fan:9', '0,1,2;0,1,3', 'spiral', 5)]
    calls += [('limits', cls, (five, 'fan:0', v)) for v in (
        [[0, 1]], [[1, 0], [0, 1]], [[-1, 1], [0, 1]], [[np.nan, 1], [0, 1]], 'x')]
    loop = cls(five, 'fan:0')
    name, width = ('signs', 3) if cls is PlanarLoop else ('dihedrals', 2)
    good = [0.5] * width if cls is SpatialLoop else [1] * width
    calls += [('outside DStretch', loop.forward, ([1.0, 2.5], good)),
              ('diagonals', loop.forward, ([1.0], good))]
    calls += [(name, loop.forward, ([1.0, 1.0], v)) for v in (
        [1] * (width + 1), [[1] * width] * 2, [np.nan] * width)]
    if cls is PlanarLoop:                                    # 2, and 0 at a regular triangle
        calls += [('signs', loop.forward, ([1.0, 1.0], v)) for v in ([1, 2, 1], [1, 0, 1])]
    points = loop.sample(1, rng=0).points[0]
    calls += [('points', loop.inverse, (v,)) for v in (
        points[:4], points[..., :1], np.zeros(3), points * 1.01)]
    calls += [(field, loop.sample, v) for field, v in (
        ('count', (0, 'fast', 0)), ('count', (1.5, 'fast', 0)), ('count', (True, 'fast', 0)),
        ('method', (1, 'gibbs', 0)), ('rng', (1, 'fast', 'seed')))]
    for field, call, args in calls:
        with pytest.raises(FoldInputError, match=field):
            call(*args)


# ---------------------------------------------------------------- samples, charts, convexity


@pytest.mark.parametrize('cls', LOOPS)
def test_samples_of_every_method_place_every_triangle(cls):
    rng = np.random.default_rng(10)
    for k in range(5):
        n = int(rng.integers(4, 10))
        loop = cls(closable(rng, n), some_tree(rng, n, k))
        for method in METHODS:
            samples = loop.sample(COUNT[method], method, rng)
            check_deformations(loop, samples)
            assert not samples.singular.any()
            if cls is PlanarLoop:
                assert np.all(np.abs(samples.orientation) == 1)


@pytest.mark.parametrize('cls', LOOPS)
def test_inverse_and_forward_invert_each_other(cls):
    rng = np.random.default_rng(11)
    dim = 2 if cls is PlanarLoop else 3
    for k in range(8):
        n = int(rng.integers(4, 10))
        tree = some_tree(rng, n, k)
        # any polygon of random joints, seen in a random rigid placement
        joints = rng.uniform(-1.0, 1.0, (n, dim))
        loop = cls(distance(joints, np.arange(n), (np.arange(n) + 1) % n), tree)
        x, orientation = loop.inverse(joints)
        placed = loop.forward(x, orientation)
        check_deformations(loop, placed)
        assert_rigidly_equal(placed.points, joints)
        # and the other way round: forward then inverse, also after a rigid motion
        samples = loop.sample(20, 'fast', rng)
        x, orientation = loop.inverse(loop.forward(samples.diagonals, samples.orientation).points)
        assert np.abs(x - samples.diagonals).max() < TOL
        assert np.abs(wrap(orientation - samples.orientation)).max() < TOL
        turn, _ = np.linalg.qr(rng.standard_normal((dim, dim)))
        x, orientation = loop.inverse(samples.points @ turn.T + rng.standard_normal(dim))
        assert np.abs(x - samples.diagonals).max() < TOL
        want = samples.orientation * np.sign(np.linalg.det(turn))     # a mirror flips them
        assert np.abs(wrap(orientation - want)).max() < TOL


@pytest.mark.parametrize('cls', LOOPS)
def test_midpoints_of_samples_are_deformations(cls):
    rng = np.random.default_rng(12)
    for k in range(4):
        n = int(rng.integers(5, 10))
        loop = cls(closable(rng, n), some_tree(rng, n, k))
        a, b = (loop.sample(COUNT['lp'], method, rng) for method in ('uniform', 'lp'))
        middle = 0.5 * (a.diagonals + b.diagonals)
        assert loop.stretch.contains(middle).all()
        check_deformations(loop, loop.forward(middle, a.orientation))


# ---------------------------------------------------------------- closed forms


def test_four_bar_diagonal_ranges_and_grashof():
    rng = np.random.default_rng(13)
    checked = {True: 0, False: 0}
    while min(checked.values()) < 40:
        lengths = closable(rng, 4)
        s, p, q, big = np.sort(lengths)
        if abs(s + big - p - q) < 0.02:
            continue
        grashof = s + big < p + q
        shortest = int(np.argmin(lengths))
        for anchor in range(4):                  # diagonal (K, K + 2) spans joints K+1, K+3
            loop = PlanarLoop(lengths, f'fan:{anchor}')
            lo, hi = loop.ranges[0]
            a, b, c, d = np.roll(lengths, -anchor)
            assert np.isclose(lo, max(abs(a - b), abs(c - d)), rtol=0, atol=TOL)
            assert np.isclose(hi, min(a + b, c + d), rtol=0, atol=TOL)
            for joint in ((anchor + 1) % 4, (anchor + 3) % 4):
                left, right = lengths[joint - 1], lengths[joint]
                full = abs(lo - abs(left - right)) < TOL and abs(hi - (left + right)) < TOL
                assert full == (grashof and joint in (shortest, (shortest + 1) % 4))
        checked[bool(grashof)] += 1
    four = PlanarLoop([1.0, 2.0, 1.5, 1.2], '0,1,3;1,2,3')
    assert np.allclose(four.ranges, [[max(2.0 - 1.5, 1.2 - 1.0), min(2.0 + 1.5, 1.2 + 1.0)]])


def five_bar_slacks(lengths, x, y) -> np.ndarray:
    """The inequalities of triangles (0,1,2), (0,2,3), (0,3,4) of fan:0 with x = |P0 P2|,
    y = |P0 P3|, written out by hand (..., 7)."""
    l0, l1, l2, l3, l4 = lengths
    return np.stack([x - abs(l0 - l1), l0 + l1 - x,              # (0,1,2): L0, L1, x
                     y + l2 - x, x + y - l2, x + l2 - y,          # (0,2,3): x, L2, y
                     y - abs(l3 - l4), l3 + l4 - y], axis=-1)     # (0,3,4): y, L3, L4


@pytest.mark.parametrize('lengths', [[1.0, 0.8, 1.2, 0.9, 1.1], [2.0, 0.5, 1.0, 1.1, 0.7],
                                     [0.6, 0.6, 0.6, 0.6, 2.0]])
def test_five_bar_stretch_is_the_hand_written_polygon(lengths):
    loop = PlanarLoop(lengths, 'fan:0')
    assert loop.tree.diagonals.tolist() == [[0, 2], [0, 3]]
    h = 0.01                                                        # grid step, m
    x, y = np.meshgrid(np.arange(0, 4, h), np.arange(0, 4, h), indexing='ij')
    slack = five_bar_slacks(lengths, x, y)
    inside = np.all(slack >= 0, axis=-1)
    clear = np.all(np.abs(slack) > 1e-6, axis=-1)
    grid = np.stack([x, y], axis=-1)
    assert np.array_equal(loop.stretch.contains(grid)[clear], inside[clear])
    for d, values in enumerate((x, y)):
        lo, hi = loop.ranges[d]
        assert lo - TOL <= values[inside].min() < lo + 3 * h
        assert hi - 3 * h < values[inside].max() <= hi + TOL


# ---------------------------------------------------------------- exact ranges, limits


def lp_ranges(lengths, tree, limits=None) -> np.ndarray:
    """min / max of every diagonal by HiGHS on the tree's triangles: in each, every side at
    most the sum of the other two."""
    n = len(lengths)
    column = {tuple(d): n + c for c, d in enumerate(tree.diagonals.tolist())}
    rows = []
    for i, j, k in tree.triangles.tolist():
        ids = [u if v == u + 1 else v if (u, v) == (0, n - 1) else column[(u, v)]
               for u, v in ((i, j), (j, k), (i, k))]
        for far in range(3):
            rows.append(np.zeros(2 * n - 3))
            for t, e in enumerate(ids):
                rows[-1][e] += 1.0 if t == far else -1.0
    rows = np.array(rows)                                # rows @ (lengths, x) <= 0
    bounds = [(0, None)] * (n - 3) if limits is None else [tuple(b) for b in limits]
    out = np.empty((n - 3, 2))
    for d, (end, sense) in itertools.product(range(n - 3), ((0, 1.0), (1, -1.0))):
        res = scipy.optimize.linprog(sense * np.eye(n - 3)[d], A_ub=rows[:, n:],
                                     b_ub=-rows[:, :n] @ lengths, bounds=bounds, method='highs')
        assert res.status == 0
        out[d, end] = res.x[d]
    return out


def strokes(rng: np.random.Generator, loop) -> np.ndarray:
    """Random prismatic strokes (n - 3, 2), m, about an interior point, some open above."""
    centre = loop.sample(1, 'fast', rng).diagonals[0]
    limits = centre[:, None] + rng.uniform(0.02, 0.4, (loop.dimension, 2)) * [-1.0, 1.0]
    limits[rng.random(loop.dimension) < 0.3, 1] = np.inf
    return np.maximum(limits, 0.0)


def test_ranges_are_the_lp_extremes():
    rng = np.random.default_rng(14)
    hexagon = np.array([1.0, 0.7, 1.3, 0.9, 1.1, 0.8])
    trees = {frozenset(t.split(';')): t for t in (random_tree(rng, 6) for _ in range(80))}
    assert len(trees) == 14                                           # Catalan number C4
    cases = [(hexagon, spec) for spec in sorted(trees.values())]
    for k in range(10):
        n = int(rng.integers(6, 10))
        cases.append((closable(rng, n), some_tree(rng, n, k)))
    for lengths, spec in cases:
        loop = PlanarLoop(lengths, spec)
        assert np.abs(loop.ranges - lp_ranges(lengths, loop.tree)).max() < 1e-7


def test_samples_keep_within_the_limits():
    rng = np.random.default_rng(16)
    for k, cls in zip(range(6), itertools.cycle(LOOPS)):
        n = int(rng.integers(6, 10))
        loop = cls(closable(rng, n), some_tree(rng, n, k))
        limits = strokes(rng, loop)
        limited = cls(loop.lengths, loop.tree, limits)
        lo, hi = limited.ranges.T
        assert np.all((lo >= limits[:, 0] - TOL) & (hi <= limits[:, 1] + TOL))
        for method in METHODS:
            samples = limited.sample(COUNT[method], method, rng)
            check_deformations(limited, samples)
            x = samples.diagonals
            assert np.all((x >= limits[:, 0] - TOL) & (x <= limits[:, 1] + TOL))
            assert limited.stretch.contains(x).all()


def test_ranges_with_limits_are_the_lp_extremes():
    rng = np.random.default_rng(17)
    worst = 0.0
    for k in range(12):
        n = int(rng.integers(6, 10))
        loop = PlanarLoop(closable(rng, n), some_tree(rng, n, k))
        limits = strokes(rng, loop)
        limited = PlanarLoop(loop.lengths, loop.tree, limits)
        truth = lp_ranges(loop.lengths, loop.tree, np.where(np.isinf(limits), None, limits))
        worst = max(worst, np.abs(limited.ranges - truth).max())
    assert worst < 1e-7


def test_limits_that_leave_no_room_are_empty():
    lengths = [1.0, 0.8, 1.2, 0.9, 1.1]
    loop = PlanarLoop(lengths, 'fan:0')
    (x_lo, x_hi), (y_lo, y_hi) = loop.ranges
    with pytest.raises(EmptyStretchError, match='within the limits'):
        PlanarLoop(lengths, 'fan:0', [[x_hi + 0.1, x_hi + 0.2], [0, np.inf]])
    # each stroke meets its own range, but triangle (0,2,3) needs y <= x + L2
    x_cap = x_lo + 0.05
    assert x_cap + lengths[2] + 0.05 < y_hi
    with pytest.raises(EmptyStretchError, match='within the limits'):
        SpatialLoop(lengths, 'fan:0', [[x_lo, x_cap], [x_cap + lengths[2] + 0.05, y_hi]])
    tight = PlanarLoop(lengths, 'fan:0', [[x_lo, x_cap], [0, np.inf]])
    assert tight.ranges[1, 1] == pytest.approx(min(x_cap + lengths[2], y_hi), abs=TOL)
    with pytest.raises(FoldInputError, match='outside DStretch'):
        tight.forward([x_cap + 0.01, 1.0], [1, 1, 1])
