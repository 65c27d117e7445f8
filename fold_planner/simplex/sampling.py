"""Samplers of DStretch.

``fast``
    Exact structured sampler (the paper's "own solving method").  The tree is
    rooted at a central diagonal; :class:`~fold_planner.simplex.stretch.DStretch`
    already holds, for every diagonal, the exact interval allowed by the
    triangles below it.  Drawing goes root to leaves, one tree level at a
    time: the root diagonal uniformly in its range, then in each triangle,
    given its parent edge ``x``, one child edge uniformly in the interval that
    still leaves room for the other, then the other uniformly in what remains.
    Every draw is feasible by construction and none is rejected.  Drawn
    uniformly, conditionals of a long chain pinch towards a face (the gap to
    it shrinks by a uniform factor per level), so the draw ``t`` is pulled
    towards the Chebyshev centre ``c``: the sample is ``c + u (t - c)``, ``u``
    uniform in ``[0, 1)``, feasible by convexity and with every slack at least
    ``(1 - u)`` times the centre's.  The law is not uniform, but has a positive
    density on all of DStretch, so samples are interior (no singular
    triangle) with probability 1.  The work is O(n) per sample, vectorised
    over the batch and over the triangles of a tree level.  A deep tree (the
    fan has ``n / 2`` levels) and a small batch would spend the time in
    per-level overhead, so such draws go over a balanced tree of the same
    polygon (``log2 n`` levels), are placed and measured in the user's tree.  From
    ``kernels.COMPILED_FROM`` creases on, spherical draws run compiled in the user's
    tree (:mod:`fold_planner.simplex.kernels`).
``uniform``
    Coordinate hit-and-run (the Gibbs sampler of the uniform law on DStretch).
    Chains start at ``fast`` samples and run ``sweeps`` full sweeps; each
    sweep redraws every diagonal uniformly on its chord given the others (the kind's
    exact third side in both of its triangles, cut by the diagonal's bounds and limits).
    Diagonals that share no triangle are redrawn together.  The uniform law
    is stationary and each step keeps the chain inside DStretch; with the
    default 20 sweeps the coordinate means and variances agree with long
    runs (see ``test/test_sampling.py``), but mixing of Gibbs samplers slows
    on long thin polytopes, so raise ``sweeps`` there.
``lp``
    Reference baseline: per sample one HiGHS LP with a random objective gives
    a vertex ``v`` of DStretch; the sample is ``c + u (v - c)`` with ``c`` the
    Chebyshev centre and ``u`` uniform in ``[0, 1)``.
"""

from functools import partial
from typing import List, Optional, Tuple

import numpy as np
import scipy.optimize

from fold_planner import budget
from fold_planner.simplex import kernels, placement
from fold_planner.simplex.kinds import SPHERE
from fold_planner.simplex.polytope import uniform_in
from fold_planner.simplex.stretch import DStretch

METHODS = ('fast', 'uniform', 'lp')

#: Largest ``count * n`` that routes fast draws of a deep tree over a balanced tree.
BALANCED_ROUTE_SIZE = 20_000

#: Default number of hit-and-run sweeps of the ``uniform`` sampler.
UNIFORM_SWEEPS = 20

#: Crease-deformations (samples x n) drawn at once: a chunk of ``fast`` draws takes about
#: 10 ms, and :func:`fold_planner.budget.check` runs between chunks (and between sweeps).
CHUNK_WORK = 100_000


def _tree_draw(stretch: DStretch, count: int, rng: np.random.Generator) -> np.ndarray:
    """Root-to-leaves draws over ``stretch.tree``, shape (count, n - 3), the kind's unit."""
    return stretch.draw(rng.random((2 * len(stretch.tree.triangles) + 1, count)))


def _balanced_draw(stretch: DStretch, count: int, rng: np.random.Generator) -> np.ndarray:
    """Draws over a balanced tree of the same polygon, measured in ``stretch.tree``."""
    balanced = stretch.balanced
    lengths = balanced.lengths(_tree_draw(balanced, count, rng))
    orientation = random_orientation(balanced.kind, balanced.tree.n, count, rng)
    points = placement.place(balanced.tree, balanced.kind, lengths, orientation)
    return placement.measure(stretch.tree, stretch.kind, points)[:, stretch.tree.n:]


def random_signs(rng: np.random.Generator, shape: Tuple[int, int]) -> np.ndarray:
    """Independent fair signs +-1, int8, of ``shape``: one random bit each (random bytes
    unpacked, ten times faster than ``rng.choice`` at a thousand signs a sample)."""
    size = int(np.prod(shape))
    bits = np.unpackbits(rng.integers(0, 256, size=(size + 7) // 8, dtype=np.uint8))[:size]
    return (bits.view(np.int8) * np.int8(2) - np.int8(1)).reshape(shape)


def random_orientation(kind, n: int, count: int, rng: np.random.Generator) -> np.ndarray:
    """Random orientation data: signs +-1, shape (count, n - 2), int8, or dihedral angles
    uniform in ``[-pi, pi)``, shape (count, n - 3), rad."""
    if kind.orientation == 'dihedral':
        return rng.uniform(-np.pi, np.pi, size=(count, n - 3))
    return random_signs(rng, (count, n - 2))


def sample_fast(stretch: DStretch, count: int, rng: np.random.Generator,
                total: Optional[int] = None) -> np.ndarray:
    """Exact structured samples of DStretch, shape (count, n - 3), the kind's unit.

    ``total``: the size of the whole batch when this is a chunk of it (default ``count``);
    it chooses the route (a balanced tree for small batches of deep trees), the same for
    every chunk, so that all samples of a batch have one distribution.
    """
    if stretch.kind is SPHERE and kernels.compiled_for(stretch.tree.n):
        return kernels.draw(stretch, count, rng)
    return numpy_fast(stretch, count, rng, total)


def numpy_fast(stretch: DStretch, count: int, rng: np.random.Generator,
               total: Optional[int] = None) -> np.ndarray:
    """:func:`sample_fast` in numpy at any size (the compiled draws' reference)."""
    deep = len(stretch.tree.levels) > 2 * len(stretch.balanced.tree.levels)
    small = (count if total is None else total) * stretch.tree.n <= BALANCED_ROUTE_SIZE
    draw = (_balanced_draw if deep and small else _tree_draw)(stretch, count, rng)
    centre, _ = stretch.chebyshev_center
    return centre + rng.random((count, 1)) * (draw - centre)


def _colour_classes(stretch: DStretch) -> List[np.ndarray]:
    """Groups of diagonals no two of which share a triangle (greedy colouring)."""
    tree = stretch.tree
    n = tree.n
    colour = np.full(stretch.dimension, -1)
    for d in range(stretch.dimension):
        used = {colour[e - n] for t in tree.diagonal_triangles[d] for e in tree.triangle_edges[t]
                if e >= n}
        colour[d] = min(set(range(len(used) + 1)) - used)
    return [np.flatnonzero(colour == c) for c in range(colour.max() + 1)]


def sample_uniform(stretch: DStretch, count: int, rng: np.random.Generator,
                   sweeps: int = UNIFORM_SWEEPS, total: Optional[int] = None) -> np.ndarray:
    """Approximately uniform samples of DStretch by hit-and-run, shape (count, n - 3), the
    kind's unit, started from :func:`sample_fast` draws (``total`` as there)."""
    tree = stretch.tree
    n = tree.n
    edges = np.empty((count, n + stretch.dimension))
    edges[:, :n] = stretch.sides
    edges[:, n:] = sample_fast(stretch, count, rng, total)
    diagonals = n + np.arange(stretch.dimension)
    tri_edges = tree.triangle_edges[tree.diagonal_triangles]          # (d, 2, 3)
    others = np.sort(np.where(tri_edges == diagonals[:, None, None],
                              -1, tri_edges), axis=-1)[..., 1:]       # (d, 2, 2)
    classes = [(diag, others[diag], stretch.bounds[n + diag].T)
               for diag in _colour_classes(stretch)]
    for _ in range(sweeps):
        budget.check()
        for diag, other, bounds in classes:
            lo, hi = stretch.kind.chord(other, diagonals[diag], edges[:, other])
            if stretch.limits is not None:      # the kind's chords keep its own bounds
                lo, hi = np.maximum(lo, bounds[0]), np.minimum(hi, bounds[1])
            edges[:, n + diag] = np.clip(uniform_in(rng.random(lo.shape), lo, hi), *bounds)
    return edges[:, n:]


def sample_lp(stretch: DStretch, count: int, rng: np.random.Generator) -> np.ndarray:
    """Baseline samples from one HiGHS LP each, shape (count, n - 3), the kind's unit."""
    a, b = stretch.matrix
    centre, _ = stretch.chebyshev_center
    out = np.empty((count, stretch.dimension))
    for s in range(count):
        budget.check()
        res = scipy.optimize.linprog(rng.standard_normal(stretch.dimension), A_ub=a, b_ub=b,
                                     bounds=(None, None), method='highs')
        vertex = res.x if res.status == 0 else centre      # a failed LP: the centre itself
        out[s] = centre + rng.random() * (vertex - centre)
    return out


def in_chunks(compute, n: int, batched: bool, *arrays: np.ndarray) -> np.ndarray:
    """``compute(*arrays)`` over chunks of their leading (batch) axis, joined.

    Chunks hold ``CHUNK_WORK`` crease-deformations (``n`` creases each), with
    :func:`fold_planner.budget.check` between them; a single deformation (``batched``
    False) and small batches are computed at once.
    """
    step = max(1, CHUNK_WORK // n)
    if not batched or len(arrays[0]) <= step:
        return compute(*arrays)
    first = compute(*(a[:step] for a in arrays))
    out = np.empty((len(arrays[0]),) + first.shape[1:], dtype=first.dtype)
    out[:step] = first
    for start in range(step, len(arrays[0]), step):
        budget.check()
        out[start:start + step] = compute(*(a[start:start + step] for a in arrays))
    return out


def sample(stretch: DStretch, count: int, method: str, rng: np.random.Generator) -> np.ndarray:
    """Dispatch to a sampler by name (one of ``METHODS``), in chunks of ``CHUNK_WORK``
    crease-deformations with :func:`fold_planner.budget.check` between them.

    Returns shape (count, n - 3), the kind's unit: O(count n) memory.
    """
    if stretch.dimension == 0:
        return np.empty((count, 0))
    sampler = {'fast': partial(sample_fast, total=count),
               'uniform': partial(sample_uniform, total=count), 'lp': sample_lp}[method]
    step = max(1, CHUNK_WORK // stretch.tree.n)
    if count <= step:
        return sampler(stretch, count, rng)
    out = np.empty((count, stretch.dimension))
    for first in range(0, count, step):
        budget.check()
        out[first:first + step] = sampler(stretch, min(step, count - first), rng)
    return out
