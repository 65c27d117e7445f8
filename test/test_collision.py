"""Collisions of one vertex: arc crossings against a brute-force reference and on real folds."""

import time

import numpy as np
import pytest

from fold_planner import FoldInputError, SingleVertexFold
from fold_planner.geometry.spherical import central_angle
from fold_planner.patterns import collision
from fold_planner.patterns.collision import (arc_crossings, arcs_cross, crossing_pairs,
                                             first_crossing, first_crossings, path_collision)
from conftest import PAPER_DEG, PAPER_TREE, random_sector_angles

# ---------------------------------------------------------------- brute-force reference


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _slerp(p, q, t):
    """Points of minor arcs ``p q`` at parameters ``t``: (K, 3), (K, 3), (K, m) -> (K, m, 3)."""
    theta = central_angle(p, q)[:, None, None]
    t = t[..., None]
    return (np.sin((1 - t) * theta) * p[:, None] + np.sin(t * theta) * q[:, None]) \
        / np.sin(theta)


def _zoom(t, near):
    """Parameter range of the samples flagged ``near`` plus one sample either side."""
    m = t.shape[1]
    has = near.any(axis=1)
    first = np.where(has, np.argmax(near, axis=1) - 1, 0).clip(0, m - 1)
    last = np.where(has, m - np.argmax(near[:, ::-1], axis=1), m - 1).clip(0, m - 1)
    rows = np.arange(len(t))
    return t[rows, first], t[rows, last]


def brute_cross(a, b, c, d, samples=400, rounds=3, batch=32):
    """Whether minor arcs AB and CD meet, by dense sampling, shapes (K, 3) -> (K,) bool.

    Arcs whose midpoints are further apart than their half lengths together
    cannot meet (triangle inequality).  For the others, each round samples
    both arcs (``samples`` points each) and keeps, on each arc, the range of
    samples within two spacings of the other arc; meeting arcs have samples
    within one spacing ``h`` of each other, arcs a distance ``D`` apart none
    closer than ``D``.  After the last round the arcs are said to meet when
    their closest samples are within ``h`` (about 1e-6 rad).
    """
    out = np.zeros(len(a), dtype=bool)
    lengths = central_angle(a, b), central_angle(c, d)
    apart = central_angle(_unit(a + b), _unit(c + d)) > (lengths[0] + lengths[1]) / 2 + 1e-6
    close = np.flatnonzero(~apart)
    for s in range(0, len(close), batch):
        part = close[s:s + batch]
        k = len(a[part])
        ranges = [np.zeros(k), np.ones(k), np.zeros(k), np.ones(k)]
        for r in range(rounds):
            grid = np.linspace(0.0, 1.0, samples)
            t1 = ranges[0][:, None] + (ranges[1] - ranges[0])[:, None] * grid
            t2 = ranges[2][:, None] + (ranges[3] - ranges[2])[:, None] * grid
            dots = _slerp(a[part], b[part], t1) @ np.swapaxes(_slerp(c[part], d[part], t2), 1, 2)
            h = np.maximum(lengths[0][part] * (ranges[1] - ranges[0]),
                           lengths[1][part] * (ranges[3] - ranges[2])) / (samples - 1)
            if r == rounds - 1:
                out[part] = dots.max(axis=(1, 2)) >= np.cos(h)
                break
            near = np.cos(2 * h)[:, None]
            ranges = [*_zoom(t1, dots.max(axis=2) >= near), *_zoom(t2, dots.max(axis=1) >= near)]
    return out


def random_arcs(rng, count, lo=0.05, hi=np.pi - 0.02):
    """Minor arcs with random position, direction and length in ``(lo, hi)``: (K, 3) twice."""
    a = _unit(rng.normal(size=(count, 3)))
    t = _unit(np.cross(a, rng.normal(size=(count, 3))))
    length = rng.uniform(lo, hi, count)[:, None]
    return a, np.cos(length) * a + np.sin(length) * t


def arc_through(rng, x, count):
    """Random minor arcs containing the points ``x`` (K, 3) somewhere inside."""
    t = _unit(np.cross(x, rng.normal(size=(count, 3))))
    before, after = rng.uniform(0.02, 1.5, (2, count, 1))
    return (np.cos(before) * x - np.sin(before) * t, np.cos(after) * x + np.sin(after) * t)


def straddle_both(a, b, c, d):
    """Test-side check: both arcs strictly straddle the other's great circle."""
    det = (lambda p, q, r: np.sum(np.cross(p, q) * r, axis=-1))
    return (det(a, b, c) * det(a, b, d) < 0) & (det(c, d, a) * det(c, d, b) < 0)


# ---------------------------------------------------------------- single arc pairs


def test_random_arcs_match_brute_force():
    rng = np.random.default_rng(7)
    k = 150
    a, b = random_arcs(rng, k)
    c, d = random_arcs(rng, k)
    x = _unit(rng.normal(size=(k, 3)))
    e, f = arc_through(rng, x, k)                  # arcs through x ...
    g, h = arc_through(rng, _unit(x + rng.normal(scale=0.05, size=(k, 3))), k)  # ... and near it
    noise = rng.normal(scale=0.05, size=(4, k, 3))
    sets = {'random': (a, b, c, d),
            'antipodal twin': (a, b, -c, -d),      # same great circles, other intersection
            'nearly antipodal ends': (a, b, _unit(-a + noise[0]), _unit(-b + noise[1])),
            'through one point': (e, f, g, h),
            'through antipodes': (e, f, -g, -h)}
    for name, (p, q, r, s) in sets.items():
        expected = brute_cross(p, q, r, s)
        got = arcs_cross(p, q, r, s)
        assert np.array_equal(got, expected), (name, np.flatnonzero(got != expected))
        assert np.array_equal(arcs_cross(r, s, p, q), got)       # symmetric
        assert np.array_equal(arcs_cross(q, p, s, r), got)       # orientation-free
    # the antipodal case is really exercised: straddling pairs whose arcs do not meet
    p, q, r, s = sets['through antipodes']
    assert straddle_both(p, q, r, s).sum() > 50
    assert not arcs_cross(p, q, r, s).any()
    assert arcs_cross(*sets['through one point']).sum() > 50


def test_collinear_overlapping_arcs_are_stacking_not_crossing():
    rng = np.random.default_rng(3)
    ez = np.array([0.0, 0.0, 1.0])
    on_equator = (lambda phi: np.stack([np.cos(phi), np.sin(phi), 0 * phi], axis=-1))
    phi = rng.uniform(0, 2 * np.pi, 200)
    a, b = on_equator(phi), on_equator(phi + rng.uniform(0.1, 3.0, 200))
    c, d = on_equator(phi + rng.uniform(-1, 1, 200)), on_equator(phi + rng.uniform(0.5, 3, 200))
    assert not arcs_cross(a, b, c, d).any()
    wobble = rng.normal(scale=1e-12, size=(4, 200, 1)) * ez       # rounding of a folded state
    assert not arcs_cross(a + wobble[0], b + wobble[1], c + wobble[2], d + wobble[3]).any()
    assert not arcs_cross(a, b, a, b).any()


def test_endpoint_contact_is_not_a_crossing():
    a, b = np.array([1.0, 0, 0]), np.array([0, 1.0, 0])
    mid = _unit(a + b)
    up, down = _unit(mid + [0, 0, 1]), _unit(mid - [0, 0, 1])
    for c, d in [(mid, up), (down, mid), (a, up), (b, down), (up, a)]:
        assert not arcs_cross(a, b, c, d)
        assert not arcs_cross(c, d, a, b)
    assert arcs_cross(a, b, up, down)
    # a contact that overshoots by 1e-8 crosses with the default tol, not with a coarse one
    tip = _unit(mid - 1e-8 * np.array([0, 0, 1.0]))
    assert arcs_cross(a, b, up, tip)
    assert not arcs_cross(a, b, up, tip, tol=1e-7)


def test_shallow_crossings_beyond_tol_are_found():
    a, b = np.array([1.0, 0, -1e-6]), np.array([0, 1.0, 1e-6])
    c, d = np.array([1.0, 0, 1e-6]), np.array([0, 1.0, -1e-6])
    assert arcs_cross(a, b, c, d)
    assert not arcs_cross(a, b, -c, -d)


# ---------------------------------------------------------------- polygons of real folds


#: A tree of the hexagon without diagonals (i, i + 3): flat 60 deg x 6 is not super-singular.
HEX_TREE = '0,1,2;2,3,4;0,4,5;0,2,4'


def flat_state(fold):
    """Forward kinematics of the flat state of a developable fold (diagonals by hand)."""
    cumulative = np.concatenate([[0.0], np.cumsum(fold.sector_angles)])
    i, k = fold.tree.diagonals.T
    span = cumulative[k] - cumulative[i]
    return fold.forward(np.minimum(span, 2 * np.pi - span), np.zeros(fold.n - 2, dtype=int))


def test_flat_states_are_collision_free():
    rng = np.random.default_rng(11)
    folds = [SingleVertexFold(np.radians([60] * 6), HEX_TREE),
             SingleVertexFold(np.radians(PAPER_DEG), PAPER_TREE),
             *(SingleVertexFold(random_sector_angles(rng, n, True), 'fan:1') for n in (5, 9, 40))]
    for fold in folds:
        points = flat_state(fold).crease_directions
        assert np.abs(points[:, 2]).max() < 1e-12
        assert first_crossing(points) is None


def test_fully_folded_stacked_states_are_collision_free():
    # 90-90-90-90 folded in half along creases 0 and 2: crease 3 lands on crease 1
    half = np.array([[1.0, 0, 0], [0, 1, 0], [-1, 0, 0], [0, 1, 0]])
    assert np.allclose(central_angle(half, np.roll(half, -1, axis=0)), np.pi / 2)
    assert not arc_crossings(half)
    assert not arc_crossings(half + np.random.default_rng(1).normal(scale=1e-13, size=(4, 3)))
    # a generic flat-foldable degree 4 at the folded end of DStretch [30, 170] deg
    fold = SingleVertexFold(np.radians([70, 100, 110, 80]))
    folded = fold.forward(np.radians([30]), [0, 0])
    assert np.allclose(np.abs(folded.fold_angles), np.pi)
    assert not arc_crossings(folded.crease_directions)


def test_flat_folded_degree_six_stack():
    """Creases on the equator at alternating cumulative angles: a fully folded stack."""
    alpha = np.radians([40, 70, 80, 50, 60, 60])     # Kawasaki: 40 + 80 + 60 = 180
    phi = np.concatenate([[0.0], np.cumsum(alpha * (-1.0) ** np.arange(6))[:-1]])
    points = np.stack([np.cos(phi), np.sin(phi), np.zeros(6)], axis=-1)
    fold = SingleVertexFold(alpha)
    assert fold.flat_foldable
    fold.inverse(points, atol=1e-12)                 # a deformation of this fold: no raise
    assert not arc_crossings(points)
    wobble = np.random.default_rng(0).normal(scale=1e-13, size=(6, 3))
    assert not arc_crossings(points + wobble)


def test_degree_four_motions_are_collision_free():
    fold = SingleVertexFold(np.radians([70, 100, 110, 80]))
    beta = np.radians(np.linspace(30, 170, 2001))[1:-1, None]
    for signs in [(1, 1), (1, -1), (-1, 1), (-1, -1)]:
        path = fold.forward(beta, np.broadcast_to(signs, (len(beta), 2)))
        assert path_collision(path.crease_directions) is None


def figure_eight():
    """Degree-6 polygon drawn as a figure eight in a gnomonic chart (great circles are lines)."""
    xy = 0.3 * np.array([(-1, 1), (1, -1), (1.5, 0), (1, 1), (-1, -1), (-1.5, 0)])
    return _unit(np.column_stack([xy, np.ones(6)]))


def test_figure_eight_reports_the_right_pair():
    points = figure_eight()
    assert crossing_pairs(points).tolist() == [[0, 3]]
    assert first_crossing(points) == (0, 0, 3)
    # the same pose as a deformation of its fold, through inverse and forward kinematics
    fold = SingleVertexFold(central_angle(points, np.roll(points, -1, axis=0)))
    beta, signs = fold.inverse(points)
    again = fold.forward(beta, signs).crease_directions
    assert first_crossings(again).tolist() == [0, 3]
    path = np.concatenate([np.repeat(flat_state(SingleVertexFold(np.radians([60] * 6), HEX_TREE))
                                     .crease_directions[None], 12, axis=0),
                           np.roll(points, 1, axis=0)[None]])
    assert path_collision(path) == 'panels 1 and 4 intersect at point 12'


def _all_pairs(points):
    """Brute-force crossing matrix of non-adjacent arcs of (N, n, 3) polygons, (N, n, n)."""
    count, n = points.shape[:2]
    i, j = np.array([(i, j) for i in range(n) for j in range(i + 1, n)
                     if (j - i) % n not in (1, n - 1)]).T
    nxt = np.roll(points, -1, axis=1)
    ends = (points[:, i], nxt[:, i], points[:, j], nxt[:, j])
    hit = brute_cross(*(p.reshape(-1, 3) for p in ends))
    out = np.zeros((count, n, n), dtype=bool)
    out[:, i, j] = hit.reshape(count, -1)
    return out


@pytest.mark.parametrize('degrees, tree, share', [
    # measured with these 4000 samples (random strata): 51.2 % self-intersect (51.4 % of
    # 20000 with seed 3; 49.5 % for 60 deg x 6); antipodal straddles never occur here
    (PAPER_DEG, PAPER_TREE, 0.512),
    # a cone with perimeter 770 deg: 83.5 % intersect, and 16.5 % of the samples would be
    # misjudged without the test of which intersection of the great circles is on the arcs
    ((100, 150, 120, 170, 90, 140), 'fan:0', 0.835),
])
def test_random_degree_six_samples_match_brute_force(degrees, tree, share):
    fold = SingleVertexFold(np.radians(degrees), tree)
    points = fold.sample(4000, rng=np.random.default_rng(5)).crease_directions
    crossing = arc_crossings(points)
    assert abs(crossing.mean() - share) < 0.05
    some = points[:150]
    reference = _all_pairs(some)
    assert np.array_equal(crossing[:150], reference.any(axis=(1, 2)))
    first = first_crossings(some)
    for k in range(len(some)):
        assert crossing_pairs(some[k]).tolist() == np.argwhere(reference[k]).tolist()
        expected = np.argwhere(reference[k])[0].tolist() if reference[k].any() else [-1, -1]
        assert first[k].tolist() == expected


def test_chunks_give_the_same_answer(monkeypatch):
    fold = SingleVertexFold(np.radians([60] * 6))
    points = fold.sample(500, rng=np.random.default_rng(2)).crease_directions
    whole = first_crossings(points)
    expected_first = first_crossing(points)
    monkeypatch.setattr(collision, 'CHUNK_ENTRIES', 100)         # 2 configurations a chunk
    assert np.array_equal(first_crossings(points), whole)
    assert first_crossing(points) == expected_first
    k = expected_first[0]
    assert k == int(np.argmax(whole[:, 0] >= 0))
    assert first_crossings(points.reshape(5, 100, 6, 3)).shape == (5, 100, 2)
    assert arc_crossings(points.reshape(5, 100, 6, 3)).shape == (5, 100)


def test_thousand_creases():
    t = 2 * np.pi * (np.arange(1000) + 0.5) / 1000
    lemniscate = _unit(np.column_stack([0.5 * np.cos(t), 0.25 * np.sin(2 * t), np.ones(1000)]))
    start = time.perf_counter()
    assert crossing_pairs(lemniscate).tolist() == [[249, 749]]
    assert first_crossing(lemniscate) == (0, 249, 749)
    elapsed = time.perf_counter() - start                       # measured about 0.05 s
    assert elapsed < 5.0
    cone = _unit(np.column_stack([0.3 * np.cos(t), 0.3 * np.sin(t), np.ones(1000)]))
    assert first_crossing(cone) is None
    cone[:, 2] = 0.0                                            # all on one great circle
    assert first_crossing(cone) is None


def test_triangles_never_cross():
    assert not arc_crossings(np.eye(3))
    assert crossing_pairs(np.eye(3)).shape == (0, 2)


@pytest.mark.parametrize('points, text', [
    (np.zeros((4, 2)), 'shape'),
    (np.zeros((2, 3)), 'shape'),
    ([[1, 0, 0], [0, 1, 0], [0, 0, 0], [0, 0, 1]], 'non-zero'),
    ([[1, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], 'coincident or antipodal'),
    ([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, 0, 1]], 'coincident or antipodal'),
    ('abc', 'points'),
])
def test_bad_points(points, text):
    with pytest.raises(FoldInputError, match='points') as err:
        arc_crossings(points)
    assert text in str(err.value)


def test_bad_tol_and_single_configuration_shape():
    with pytest.raises(FoldInputError, match='tol'):
        arc_crossings(figure_eight(), tol=-1.0)
    with pytest.raises(FoldInputError, match='tol'):
        first_crossing(figure_eight(), tol='x')
    with pytest.raises(FoldInputError, match='one configuration'):
        crossing_pairs(figure_eight()[None])
    with pytest.raises(FoldInputError, match='c, d'):
        arcs_cross([1, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, 1])
