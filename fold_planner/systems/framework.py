"""Points in R^3 under distance constraints, with a construction tree of tetrahedra.

The general system of the paper's Section II in space (Theorem 1, Fig. 7): any number of
points, links between some of them (fixed lengths, or ranges such as a prismatic joint's
stroke), and a tree of tetrahedra (:mod:`fold_planner.simplex.point_tree`) whose edges
include every link.  The shape parameters are the squared lengths of the tree edges that
are not fixed links; DStretch is the spectrahedron where every tetrahedron's Gram matrix is
positive semidefinite (:mod:`fold_planner.simplex.spectrahedron`), DFlip a sign per
tetrahedron.  A multi-vertex fold whose panels are triangles is one: points are the pattern
vertices, links the panel edges (creases and borders), and two vertices sharing a crease
share the tetrahedron of the two triangles beside it (Fig. 7).
"""

from functools import cached_property
from typing import Mapping, Optional, Tuple

import numpy as np

from fold_planner import budget
from fold_planner.disjoint_sets import DisjointSets
from fold_planner.errors import EmptyStretchError, FoldInputError, SuperSingularError
from fold_planner.inputs import as_batch, positive_values, sample_request
from fold_planner.simplex.point_tree import (make_tetrahedron_tree, measure_points,
                                             place_points, SLOTS)
from fold_planner.simplex.sampling import random_signs
from fold_planner.simplex.spectrahedron import Spectrahedron
from fold_planner.tolerances import TOLERANCE

#: Sampling methods of a framework.
METHODS = ('fast', 'uniform')
#: Hit-and-run steps of the ``uniform`` sampler by default (at least; 3 per parameter
#: beyond), and at most.
SWEEPS = 20
MAX_STEPS = 100_000


def _slot_basis() -> np.ndarray:
    """``dG / dD[slot]`` of a tetrahedron's Gram matrix (DESIGN.md section 3), (6, 3, 3)."""
    basis = np.zeros((6, 3, 3))
    for j, (a, b) in enumerate(SLOTS):
        if a == 0:
            basis[j, b - 1, :] += 0.5
            basis[j, :, b - 1] += 0.5
        else:
            basis[j, a - 1, b - 1] = basis[j, b - 1, a - 1] = -0.5
    return basis


BASIS = _slot_basis()


def _link_bounds(tree, links: Mapping) -> Tuple[np.ndarray, np.ndarray]:
    """Squared-length bounds (E,), m^2, of every tree edge: a link's ``[l^2, l^2]`` or
    ``[lo^2, hi^2]``, a diagonal's ``[0, inf]``."""
    lo, hi = np.zeros(len(tree.edges)), np.full(len(tree.edges), np.inf)
    if not isinstance(links, Mapping):
        raise FoldInputError('links: need a mapping {(a, b): length or (lo, hi)} in m')
    given = set()
    for key, value in links.items():
        try:
            a, b = (int(p) for p in key)
            bounds = np.broadcast_to(np.asarray(value, dtype=float), (2,))
        except (TypeError, ValueError):
            raise FoldInputError(f'links[{key!r}] = {value!r}: need (a, b): length or '
                                 '(lo, hi) in m') from None
        ok = np.all(bounds >= 0) and bounds[0] <= bounds[1] and np.isfinite(bounds[0]) \
            and bounds[1] >= TOLERANCE
        if not ok or np.isnan(bounds).any():
            raise FoldInputError(f'links[{key!r}] = {value!r}: a length must be finite and > 0, '
                                 'a range (lo, hi) must have 0 <= lo <= hi (hi may be inf)')
        e = tree.edge_id(a, b)
        if e in given:
            raise FoldInputError(f'links[{key!r}]: the link ({a}, {b}) is given twice')
        given.add(e)
        lo[e], hi[e] = bounds ** 2
    return lo, hi


def _block_scales(tree, fixed: np.ndarray, hi: np.ndarray, scale: float) -> np.ndarray:
    """Per tetrahedron, m^2: its largest squared fixed link, else its largest finite bound,
    else ``scale``."""
    own = fixed[tree.slot_edges].max(axis=1)
    bound = np.where(np.isfinite(hi), hi, 0.0)[tree.slot_edges].max(axis=1)
    return np.where(own > 0, own, np.where(bound > 0, bound, scale))


def _check_bounded(tree, hi: np.ndarray) -> None:
    """Every edge's length must be bounded by a path of links with finite lengths."""
    sets = DisjointSets(tree.m)
    for e in np.flatnonzero(np.isfinite(hi)):
        sets.union(int(tree.edges[e, 0]), int(tree.edges[e, 1]))
    for a, b in tree.edges.tolist():
        if sets.find(a) != sets.find(b):
            raise FoldInputError(f'links: points {a} and {b} are joined by no path of links of '
                                 'bounded length, so their distance is unbounded; add a link '
                                 'or give a range')


class FrameworkDeformations:
    """A batch of deformations of a :class:`TetrahedralFramework`.

    Attributes
    ----------
    squared : ndarray, shape (..., p)
        The shape parameters, m^2 (squared lengths of :attr:`TetrahedralFramework.edges`).
    signs : ndarray of int8, shape (..., K)
        The orientation sign of every tetrahedron.
    """

    def __init__(self, framework: 'TetrahedralFramework', squared: np.ndarray,
                 signs: np.ndarray) -> None:
        self.framework, self.squared, self.signs = framework, squared, signs

    def __len__(self) -> int:
        return len(self.squared)

    @cached_property
    def points(self) -> np.ndarray:
        """Point positions, shape (..., m, 3), m (the placement procedure)."""
        return place_points(self.framework.tree, self.framework.full(self.squared), self.signs)

    @property
    def singular(self) -> np.ndarray:
        """Flat tetrahedra (sign 0 allowed), shape (..., K)."""
        return self.framework.singular(self.squared)


class TetrahedralFramework:
    """Points in R^3 with distance links and a construction tree of tetrahedra.

    Parameters
    ----------
    tetrahedra : sequence of quadruples of int, shape (K, 4)
        The tree (:func:`~fold_planner.simplex.point_tree.make_tetrahedron_tree`): points
        ``0..K+2``; each tetrahedron after the first shares a face with an earlier one.
    links : mapping ``(a, b) -> length`` or ``(a, b) -> (lo, hi)``
        Link lengths, m (``hi`` may be ``inf``); every link an edge of the tree.  Tree
        edges that are no link are diagonals, free.

    Raises
    ------
    FoldInputError
        A bad tree, link or length; an edge whose length no path of bounded links bounds.
    EmptyStretchError
        No configuration meets the links, or every one is flat (DStretch has no interior).
    """

    def __init__(self, tetrahedra, links: Mapping) -> None:
        self.tree = make_tetrahedron_tree(tetrahedra)
        lo, hi = _link_bounds(self.tree, links)
        _check_bounded(self.tree, hi)
        self._fixed = np.where(lo == hi, lo, 0.0)
        self._bounds = lo, hi
        #: ids (into ``tree.edges``) of the parameters: the edges that are not fixed links
        self.variable = np.flatnonzero(lo < hi)
        #: m^2: the largest squared link length, the unit of the parameters inside
        self.scale = float(hi[np.isfinite(hi)].max())
        #: m^2 per tetrahedron: its largest squared fixed link (else largest finite bound,
        #: else ``scale``); its Gram matrix is taken over this, so tolerances are its own
        self.block_scale = _block_scales(self.tree, self._fixed, hi, self.scale)
        index = np.full(len(self.tree.edges), -1)
        index[self.variable] = np.arange(len(self.variable))
        slot_vars = index[self.tree.slot_edges]
        fixed = self._fixed[self.tree.slot_edges] / self.block_scale[:, None]
        low, high = lo[self.variable] / self.scale, hi[self.variable] / self.scale
        ratio = (self.scale / self.block_scale)[:, None, None, None]
        self.body = Spectrahedron(np.einsum('kj,jab->kab', fixed, BASIS), BASIS * ratio,
                                  slot_vars, np.where(low > 0, low, -np.inf), high)
        guess = np.where(np.isfinite(high), (low + high) / 2, low + np.maximum(low, 1.0))
        start, s = self.body.feasible_start(guess)
        if start is None:
            why = ('every configuration that meets the links is flat somewhere (DStretch has '
                   'no interior)' if s <= TOLERANCE else 'no configuration meets the links')
            raise EmptyStretchError(f'links: {why}')
        self._centre = self.body.newton(start, np.zeros(self.body.p)) if self.body.p else start

    @property
    def edges(self) -> np.ndarray:
        """Point pairs of the shape parameters, shape (p, 2)."""
        return self.tree.edges[self.variable]

    dimension = property(lambda self: len(self.variable), doc='Number of shape parameters.')

    def full(self, squared: np.ndarray) -> np.ndarray:
        """Squared lengths of every tree edge, shape (..., E), m^2, from the parameters."""
        out = np.broadcast_to(self._fixed, squared.shape[:-1] + self._fixed.shape).copy()
        out[..., self.variable] = squared
        return out

    def slacks(self, squared) -> np.ndarray:
        """Least eigenvalue of every tetrahedron's Gram matrix over its
        :attr:`block_scale`, shape (..., K): all ``>= 0`` iff every tetrahedron forms (the
        ranges of ranged links aside); ``<= TOLERANCE``: flat, relative to its own size."""
        return self.body.least(np.asarray(squared, dtype=float) / self.scale)

    def singular(self, squared) -> np.ndarray:
        """Flat tetrahedra, shape (..., K)."""
        return self.slacks(squared) <= TOLERANCE

    @cached_property
    def centre(self) -> np.ndarray:
        """The analytic centre of DStretch, shape (p,), m^2: every tetrahedron well formed."""
        return self._centre * self.scale

    @cached_property
    def ranges(self) -> np.ndarray:
        """Range of every parameter over DStretch, shape (p, 2), m^2, each end within
        ``1e-10 scale`` (the barrier method's duality gap)."""
        eye = np.eye(self.body.p)
        ends = [[self.body.extreme(self._centre, sign * eye[j])[j] for sign in (1.0, -1.0)]
                for j in range(self.body.p)]
        return np.array(ends).reshape(-1, 2) * self.scale

    def super_singular(self, squared) -> np.ndarray:
        """Placements that do not determine the deformation, shape (...,): a tetrahedron
        whose new point is placed from a collinear face (a circle of positions)."""
        full = self.full(np.asarray(squared, dtype=float))
        a, b, c = (full[..., self.tree.face_edges[:, j]] for j in range(3))
        g = (a + b - c) / 2.0
        root = np.sqrt((a - b) ** 2 + 4.0 * g * g)
        least, most = ((a + b) - root) / 2.0, ((a + b) + root) / 2.0   # the face's Gram
        return np.any(least <= TOLERANCE * most, axis=-1)

    def sample(self, count: int = 1, method: str = 'fast', rng=None,
               steps: Optional[int] = None) -> FrameworkDeformations:
        """Draw ``count`` deformations with random signs (0 on flat tetrahedra).

        ``fast``: from the analytic centre ``c`` along a uniform direction ``d`` to
        ``c + u^(1/p) s d`` with ``s`` where the ray leaves DStretch: exact (inside by
        convexity), not uniform.  ``uniform``: ``steps`` of hit-and-run (each a uniform
        point of a random line's exact chord) from ``fast`` draws.  Hit-and-run mixes in
        about ``p^2`` steps and more in thin bodies: the default ``max(SWEEPS, 3 p)`` is
        uniform to the tests' resolution for a few parameters only; give more for large
        ``p``.  ``rng``: a Generator or a seed.
        """
        rng = sample_request(count, method, METHODS, self.tree.m, rng)
        p, count = self.body.p, int(count)
        if steps is None:
            steps = max(SWEEPS, 3 * p)
        elif not isinstance(steps, (int, np.integer)) or not 0 <= steps <= MAX_STEPS:
            raise FoldInputError(f'steps: {steps!r} must be an integer in [0, {MAX_STEPS}]')
        y = np.broadcast_to(self._centre, (count, p)).copy()
        if p:
            y = self._walk(y, rng, radial=True)
            for _ in range(int(steps) if method == 'uniform' else 0):
                budget.check()
                y = self._walk(y, rng, radial=False)
        squared = y * self.scale
        signs = random_signs(rng, (count, len(self.tree.tetrahedra)))
        return FrameworkDeformations(self, squared, np.where(self.singular(squared), 0, signs))

    def _walk(self, y: np.ndarray, rng: np.random.Generator, radial: bool) -> np.ndarray:
        """One step of every row along a random direction: to ``u^(1/p)`` of the ray from
        the centre (radial), or uniformly on the chord (hit-and-run)."""
        d = rng.standard_normal(y.shape)
        d /= np.linalg.norm(d, axis=-1, keepdims=True)
        lo, hi = self.body.chord(y, d)
        u = rng.random(len(y))
        s = hi * u ** (1.0 / y.shape[1]) if radial else lo + (hi - lo) * u
        return y + s[:, None] * d

    def forward(self, squared, signs) -> FrameworkDeformations:
        """Forward kinematics of one deformation or a batch.

        Parameters
        ----------
        squared : array_like, shape (..., p)
            The shape parameters, m^2, in DStretch (to ``1e-9 scale``).
        signs : array_like, shape (..., K)
            Signs in {-1, 0, 1}, 0 only on flat tetrahedra.

        Raises
        ------
        FoldInputError
            Bad shapes or values, a parameter outside DStretch.
        SuperSingularError
            A point placed from a collinear face: the deformation is not determined.
        """
        x = as_batch(squared, self.body.p, 'squared') if self.body.p else \
            np.zeros(np.shape(signs)[:-1] + (0,))
        s = as_batch(signs, len(self.tree.tetrahedra), 'signs')
        if s.shape[:-1] != x.shape[:-1] or not np.all(np.isin(s, (-1, 0, 1))):
            raise FoldInputError(f'signs: need -1, 0 or 1 per tetrahedron in a batch of shape '
                                 f'{x.shape[:-1]}, got shape {s.shape}')
        slack = self.slacks(x)
        if np.any(slack < -TOLERANCE):
            k = int(np.argmin(slack.reshape(-1, slack.shape[-1]).min(axis=0)))
            raise FoldInputError(f'squared: outside DStretch: tetrahedron {k} '
                                 f'{self.tree.tetrahedra[k].tolist()} cannot be formed')
        lo, hi = (bound[self.variable] for bound in self._bounds)
        out = np.maximum(lo - x, x - hi) / np.maximum(np.where(np.isfinite(hi), hi, lo), 1e-300)
        if np.any(out > TOLERANCE):
            j = int(np.argmax(out.reshape(-1, out.shape[-1]).max(axis=0)))
            raise FoldInputError(f'squared[{j}]: link {self.edges[j].tolist()} is outside its '
                                 f'range [{np.sqrt(lo[j]):g}, {np.sqrt(hi[j]):g}] m')
        if np.any((s == 0) & (slack > TOLERANCE)):
            k = int(np.argwhere((s == 0) & (slack > TOLERANCE))[0][-1])
            raise FoldInputError(f'signs[{k}] = 0 but tetrahedron {k} is not flat: give +-1')
        if np.any(self.super_singular(x)):
            raise SuperSingularError('squared: a point is placed from a collinear face, so it '
                                     'may turn on a circle: the deformation is not determined')
        return FrameworkDeformations(self, x, s.astype(np.int8))

    def inverse(self, points, atol: float = 1e-6) -> Tuple[np.ndarray, np.ndarray]:
        """Shape parameters (m^2) and signs from point positions (..., m, 3), any rigid
        placement; ``atol`` (m) is how far a link may miss its length or range."""
        arr = as_batch(points, 3, 'points')
        if arr.ndim < 2 or arr.shape[-2] != self.tree.m:
            raise FoldInputError(f'points: expected shape (..., {self.tree.m}, 3), got '
                                 f'{arr.shape}')
        squared, det = measure_points(self.tree, arr)
        length = np.sqrt(squared)
        miss = np.maximum(np.sqrt(self._bounds[0]) - length, length - np.sqrt(self._bounds[1]))
        if np.any(miss > atol):
            raise FoldInputError(f'points: a link misses its length or range by '
                                 f'{miss.max():.3g} m (atol {atol:g} m)')
        x = squared[..., self.variable]
        return x, np.where(self.singular(x), 0, np.sign(det)).astype(np.int8)


def vertex_framework(fold, radii=None) -> TetrahedralFramework:
    """A single-vertex fold as a point set (Approach One on the general engine): the apex is
    point 0, point ``i + 1`` lies on crease ``i`` at ``radii[i]`` (m, default 1), the links
    are the creases' segments and the panels' chords, the tetrahedra ``(0, i+1, j+1, k+1)``
    of the fold's tree triangles ``(i, j, k)``.  Its parameters are the squared diagonals
    of :class:`~fold_planner.systems.vertex_tetrahedra.TetrahedralVertexFold` (in the order
    of :attr:`TetrahedralFramework.edges`) and its signs the same."""
    n, alpha = fold.n, fold.sector_angles
    r = np.ones(n) if radii is None else positive_values(radii, 'radii', n)
    nxt = np.roll(np.arange(n), -1)
    chords = np.sqrt(r ** 2 + r[nxt] ** 2 - 2.0 * r * r[nxt] * np.cos(alpha))
    links = {(0, i + 1): r[i] for i in range(n)}
    links.update({(i + 1, int(nxt[i]) + 1): chords[i] for i in range(n)})
    apex = np.zeros((n - 2, 1), dtype=int)
    return TetrahedralFramework(np.hstack([apex, fold.tree.triangles + 1]), links)
