"""Trees of tetrahedra over point sets (TetrahedralFramework): closed forms and invariants.

The checks are independent of the engine: link lengths measured from the placed points,
Gram matrices and Cayley-Menger determinants from :mod:`fold_planner.geometry.euclidean`,
signs from determinants, ranges against Approach One's exact ranges (spherical intervals
mapped to squared lengths), and the same points as Approach One for the same fold.
"""

import numpy as np
import pytest
import scipy.stats

from fold_planner import SingleVertexFold, TetrahedralFramework, TetrahedralVertexFold
from fold_planner.errors import EmptyStretchError, FoldInputError, SuperSingularError
from fold_planner.geometry import euclidean
from fold_planner.simplex.point_tree import SLOTS
from fold_planner.systems.framework import vertex_framework


def _fig7(scale: float = 1.0):
    """Two degree-4 vertices u = 0, v = 1 sharing crease uv, triangular panels (Fig. 7):
    x = 2, y = 3 beside uv; p = 4 beyond u, r = 5 beyond v.  Flat coordinates in the plane."""
    flat = scale * np.array([[0.0, 0.0], [1.0, 0.1], [0.4, 0.9], [0.6, -0.8],
                             [-0.9, 0.1], [1.9, 0.2]])
    tets = [(0, 1, 2, 3), (0, 2, 3, 4), (1, 2, 3, 5)]
    links = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (0, 4), (2, 4), (3, 4), (1, 5), (2, 5),
             (3, 5)]
    lengths = {e: float(np.linalg.norm(flat[e[0]] - flat[e[1]])) for e in links}
    return TetrahedralFramework(tets, lengths), lengths, flat


def _kabsch_miss(p: np.ndarray, q: np.ndarray) -> float:
    p, q = p - p.mean(axis=0), q - q.mean(axis=0)
    u, _, vt = np.linalg.svd(p.T @ q)
    d = np.diag([1.0, 1.0, np.sign(np.linalg.det(vt.T @ u.T))])
    return float(np.abs(p @ (vt.T @ d @ u.T).T - q).max())


def _check_links(points: np.ndarray, lengths: dict) -> None:
    for (a, b), length in lengths.items():
        measured = np.linalg.norm(points[..., a, :] - points[..., b, :], axis=-1)
        assert np.abs(measured - length).max() < 1e-9


def _check_tetrahedra(framework, batch) -> None:
    """Every tetrahedron forms (Gram PSD, CM >= 0) and its sign is its determinant's."""
    pts = batch.points
    for k, tet in enumerate(framework.tree.tetrahedra):
        q = pts[:, tet]
        sq = [np.sum((q[:, a] - q[:, b]) ** 2, axis=-1) for a, b in SLOTS]
        assert euclidean.gram_slacks(*sq)[:, 0].min() > -1e-9 * framework.scale
        assert euclidean.cayley_menger(*sq).min() > -1e-9 * framework.scale ** 3
        det = np.linalg.det(np.stack([q[:, 1] - q[:, 0], q[:, 2] - q[:, 0],
                                      q[:, 3] - q[:, 0]], axis=1))
        regular = batch.signs[:, k] != 0
        assert np.all(np.sign(det[regular]) == batch.signs[regular, k])


FOLDS = [([45, 30, 65, 50, 70, 100], 'fan:0'), ([60, 80, 70, 90, 60], 'fan:2'),
         ([50, 40, 60, 70, 55, 45, 40], '0,1,2;0,2,6;2,3,6;3,5,6;3,4,5'),
         ([100, 80, 90, 90], 'fan:1')]


@pytest.mark.parametrize('angles, tree', FOLDS)
def test_cone_is_approach_one(angles, tree):
    """A vertex as a point set has Approach One's exact ranges and the same points."""
    rng = np.random.default_rng(7)
    fold = SingleVertexFold(np.radians(angles), tree=tree)
    radii = rng.uniform(0.6, 1.6, fold.n)
    framework = vertex_framework(fold, radii)
    cone = TetrahedralVertexFold(fold, radii)
    order = [framework.edges.tolist().index([i + 1, k + 1]) for i, k in fold.tree.diagonals]
    assert np.abs(framework.ranges[order] - cone.stretch.ranges).max() < 1e-9 * framework.scale
    batch = framework.sample(200, rng=rng)
    placed = cone.forward(batch.squared[:, order], batch.signs)
    assert max(_kabsch_miss(batch.points[i, 1:] - batch.points[i, :1], placed.points[i])
               for i in range(0, 200, 17)) < 1e-9


def test_fig7_pattern_invariants():
    """Two coupled vertices: links kept, tetrahedra formed, signs, inverse, convexity."""
    framework, lengths, _ = _fig7()
    assert framework.dimension == 1 and framework.edges.tolist() == [[2, 3]]
    for method in ('fast', 'uniform'):
        batch = framework.sample(500, method, rng=3)
        _check_links(batch.points, lengths)
        _check_tetrahedra(framework, batch)
        squared, signs = framework.inverse(batch.points)
        assert np.abs(squared - batch.squared).max() < 1e-9
        assert np.all(signs == batch.signs)
        mid = (batch.squared[::2] + batch.squared[1::2]) / 2
        assert framework.slacks(mid).min() > -1e-12


def _cone_range(framework_lengths, apex, ring):
    """Exact range of |xy|^2 in the cone of ``apex`` over the quadrilateral ``ring``
    (x, a, y, b), by the spherical intervals of Approach One."""
    d = lambda a, b: framework_lengths[(min(a, b), max(a, b))]      # noqa: E731
    radii = np.array([d(apex, q) for q in ring])
    sectors = [np.arccos((radii[i] ** 2 + radii[(i + 1) % 4] ** 2
                          - d(ring[i], ring[(i + 1) % 4]) ** 2)
                         / (2 * radii[i] * radii[(i + 1) % 4])) for i in range(4)]
    cone = TetrahedralVertexFold(SingleVertexFold(np.array(sectors), tree='fan:0'), radii)
    return cone.stretch.ranges[0]


def test_fig7_range_is_both_cones():
    """The shared diagonal xy ranges over the intersection of the two vertices' ranges."""
    framework, lengths, flat = _fig7()
    lo_u, hi_u = _cone_range(lengths, 0, (2, 4, 3, 1))
    lo_v, hi_v = _cone_range(lengths, 1, (2, 0, 3, 5))
    expected = [max(lo_u, lo_v), min(hi_u, hi_v)]
    assert np.abs(framework.ranges[0] - expected).max() < 1e-9
    assert framework.ranges[0, 1] == pytest.approx(np.sum((flat[2] - flat[3]) ** 2), abs=1e-9)
    batch = framework.sample(2000, 'uniform', rng=11)
    lo, hi = framework.ranges[0]
    assert scipy.stats.kstest((batch.squared[:, 0] - lo) / (hi - lo), 'uniform').pvalue > 1e-3


def test_gram_blocks_are_euclidean_gram():
    framework, _, _ = _fig7(2.0)
    y = framework.sample(20, rng=1).squared
    blocks = framework.body.matrices(y / framework.scale) \
        * framework.block_scale[None, :, None, None]
    full = framework.full(y)
    for k in range(3):
        sq = [full[:, framework.tree.slot_edges[k, j]] for j in range(6)]
        assert np.abs(blocks[:, k] - euclidean.gram(*sq)).max() < 1e-12


def test_ranged_link_and_rigid():
    """A prismatic link keeps its stroke; a fully linked tetrahedron has no parameter."""
    lengths = {(0, 1): 1.0, (0, 2): 1.0, (1, 2): 1.0, (0, 3): 1.0, (1, 3): 1.0,
               (2, 3): (0.5, 1.2)}
    framework = TetrahedralFramework([(0, 1, 2, 3)], lengths)
    assert framework.ranges[0] == pytest.approx([0.25, 1.44], abs=1e-9)
    batch = framework.sample(300, 'uniform', rng=2)
    length = np.linalg.norm(batch.points[:, 2] - batch.points[:, 3], axis=-1)
    assert length.min() >= 0.5 - 1e-12 and length.max() <= 1.2 + 1e-12
    lengths[(2, 3)] = 1.0
    rigid = TetrahedralFramework([(0, 1, 2, 3)], lengths)
    assert rigid.dimension == 0
    batch = rigid.sample(4, rng=0)
    _check_links(batch.points, lengths)
    assert set(batch.signs.ravel().tolist()) <= {-1, 1}


def test_a_long_stroke_and_mixed_scales():
    """A stroke beyond the other links, and a chain growing 1e6 times along a spiral: each
    tetrahedron is judged at its own size (no false flat or super-singular ones)."""
    base = {(0, 1): 1.0, (0, 2): 1.0, (1, 2): 1.0, (0, 3): 1.0, (1, 3): 1.0}
    stroke = TetrahedralFramework([(0, 1, 2, 3)], {**base, (2, 3): (1.5, np.inf)})
    assert stroke.ranges[0] == pytest.approx([2.25, 3.0], abs=1e-9)
    t = np.arange(12)
    r = 1e6 ** (t / 11)
    points = np.c_[r * np.cos(1.3 * t), r * np.sin(1.3 * t), 0.7 * r * np.cos(2.9 * t)]
    tets = [tuple(range(k, k + 4)) for k in range(9)]
    free = [(0, 3), (1, 4)]
    lengths = {(a, b): float(np.linalg.norm(points[a] - points[b]))
               for k in range(9) for a in range(k, k + 4) for b in range(a + 1, k + 4)
               if (a, b) not in free}
    spiral = TetrahedralFramework(tets, lengths)
    squared, signs = spiral.inverse(points)
    dets = [np.linalg.det(points[list(tet[1:])] - points[tet[0]]) for tet in tets]
    assert np.all(signs == np.sign(dets)) and not spiral.super_singular(squared)
    placed = spiral.forward(squared, signs).points
    assert _kabsch_miss(placed, points) < 1e-9 * np.ptp(points)
    batch = spiral.sample(100, rng=4)
    for (a, b), length in lengths.items():
        measured = np.linalg.norm(batch.points[:, a] - batch.points[:, b], axis=-1)
        assert np.abs(measured / length - 1).max() < 1e-9


def test_super_singular_and_flat():
    """The flat 90-90-90-90 vertex on fan:0: creases 0 and 2 opposite, a collinear face."""
    fold = SingleVertexFold(np.radians([90, 90, 90, 90]), tree='fan:0')
    framework = vertex_framework(fold, np.ones(4))
    assert framework.ranges[0, 1] == pytest.approx(4.0, abs=1e-9)
    with pytest.raises(SuperSingularError):
        framework.forward([4.0], [0, 0])
    regular = framework.forward([2.0], [1, -1])
    _check_links(regular.points, {(0, i): 1.0 for i in range(1, 5)})
    with pytest.raises(EmptyStretchError, match='no interior'):
        TetrahedralFramework([(0, 1, 2, 3)], {(0, 1): 1.0, (1, 2): 1.0, (0, 2): 2.0,
                                              (0, 3): 1.0, (1, 3): 1.0})


BAD = [
    (lambda: TetrahedralFramework([(0, 1, 2, 2)], {}), 'tetrahedra'),
    (lambda: TetrahedralFramework([(0, 1, 2, 3), (0, 1, 4, 5)], {}), 'tetrahedra'),
    (lambda: TetrahedralFramework([(0, 1, 2, 3), (0, 1, 2, 5)], {}), 'tetrahedra'),
    (lambda: TetrahedralFramework('abc', {}), 'tetrahedra'),
    (lambda: TetrahedralFramework([(0, 1, 2, 3)], {(0, 5): 1.0}), 'links'),
    (lambda: TetrahedralFramework([(0, 1, 2, 3)], {(0, 1): -1.0}), 'links'),
    (lambda: TetrahedralFramework([(0, 1, 2, 3)], {(0, 1): (2.0, 1.0)}), 'links'),
    (lambda: TetrahedralFramework([(0, 1, 2, 3)], {(0, 1): 1.0}), 'links'),
    (lambda: TetrahedralFramework([(0, 1, 2, 3)], [1.0]), 'links'),
    (lambda: TetrahedralFramework([(0, 1, 2, 3)], {(0, 1): 1.0, (1, 0): 1.5}), 'twice'),
    (lambda: TetrahedralFramework([(0, 1, 2, 3)], {(0, 1): 1.0, (0, 2): 1.0, (1, 2): 1.0,
                                                   (0, 3): 1.0, (1, 3): 1.0,
                                                   (2, 3): (0.5, 1.2)}).forward([0.2], [1]),
     r'squared\[0\]: link \[2, 3\] is outside its range'),
    (lambda: _fig7()[0].forward([5.0], [1, 1, 1]), 'squared'),
    (lambda: _fig7()[0].forward([0.5], [1, 1]), 'signs'),
    (lambda: _fig7()[0].forward([0.5], [1, 0, 1]), 'signs'),
    (lambda: _fig7()[0].inverse(np.zeros((6, 3))), 'points'),
    (lambda: _fig7()[0].inverse(np.zeros((5, 3))), 'points'),
    (lambda: _fig7()[0].sample(0), 'count'),
    (lambda: _fig7()[0].sample(3, 'lp'), 'method'),
]


@pytest.mark.parametrize('call, field', BAD)
def test_bad_input(call, field):
    with pytest.raises(FoldInputError, match=field):
        call()


def test_empty():
    with pytest.raises(EmptyStretchError, match='no configuration'):
        TetrahedralFramework([(0, 1, 2, 3)], {(0, 1): 1.0, (1, 2): 1.0, (0, 2): 3.0,
                                              (0, 3): 1.0, (1, 3): 1.0, (2, 3): 1.0})
