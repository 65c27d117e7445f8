"""Compiled (numba) draws of the spherical kind's DStretch, and their uniforms.

:func:`draw_levels` is ``DStretch.draw`` on given uniforms, :func:`draw_random` the same
draw with its own uniforms, equal to the numpy code to rounding.  ``numpy.random.Generator``
called from numba costs about 9 ns a draw, and the fast draw of a fan of 1000 creases takes
one per triangle: most of its time.  The uniforms are xoshiro256+ instead (Blackman and
Vigna, 2018; the top 53 bits of each output, as numpy's own doubles from 64-bit generators),
about 2 ns each with the state in registers; its state is four 64-bit words drawn from the
caller's Generator, so a seed still fixes every sample and each call advances the
Generator.  Conventions as in :mod:`fold_planner.simplex.compiled`.
"""

import math
from typing import Tuple

from numba import njit
import numpy as np

BLOCK = 16      #: samples :func:`draw_random` draws side by side (their chains overlap)
TWO_PI = 2.0 * math.pi
_jit = njit(cache=True, error_model='numpy')
_U11, _U17, _U45, _U19 = (np.uint64(k) for k in (11, 17, 45, 19))
_UNIT = 2.0 ** -53


def seeded(rng: np.random.Generator) -> np.ndarray:
    """A xoshiro256+ state, shape (4,) uint64, from ``rng`` (advanced by four draws)."""
    state = rng.integers(0, 2 ** 64, size=4, dtype=np.uint64, endpoint=False)
    return state if state.any() else np.array([1, 0, 0, 0], dtype=np.uint64)


@njit(cache=True)
def step(s0, s1, s2, s3):
    """One xoshiro256+ step on the state words: ``(u, s0, s1, s2, s3)`` with ``u`` the
    uniform of ``[0, 1)``; scalars, so that a kernel's loop keeps the state in registers."""
    result = s0 + s3
    t = s1 << _U17
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = (s3 << _U45) | (s3 >> _U19)
    return float(result >> _U11) * _UNIT, s0, s1, s2, s3


@njit(cache=True)
def uniform(state: np.ndarray) -> float:
    """The next uniform of ``[0, 1)`` from ``state`` (advanced in place)."""
    u, state[0], state[1], state[2], state[3] = step(state[0], state[1], state[2], state[3])
    return u


@_jit
def _pick(lo: float, hi: float, u: float) -> float:
    """``lo + u max(hi - lo, 0)`` (``stretch.uniform_in``), rad."""
    return lo + u * max(hi - lo, 0.0)


@_jit
def _children(x: float, lo1: float, hi1: float, lo2: float, hi2: float, u1: float,
              u2: float) -> Tuple[float, float]:
    """A triangle's child edges ``(y, z)`` given its parent edge ``x`` (``DStretch.draw``),
    their ``below`` intervals ``[lo1, hi1]``, ``[lo2, hi2]`` and uniforms ``u1``, ``u2``
    (unused where an interval is a point: the child is then ``hi``, as there), rad."""
    y = hi1
    if lo1 < hi1:
        y_lo = max(max(x - hi2, lo2 - x), lo1)
        y_hi = min(min(x + hi2, (TWO_PI - lo2) - x), hi1)
        y = min(_pick(y_lo, y_hi, u1), hi1)
    if hi2 <= lo2:
        return y, hi2
    z_lo = max(abs(x - y), lo2)
    z_hi = min(math.pi - abs(math.pi - x - y), hi2)
    return y, min(_pick(z_lo, z_hi, u2), hi2)


@_jit
def draw_levels(sector_angles: np.ndarray, below: np.ndarray, root_edge: int,
                parent: np.ndarray, children: np.ndarray, uniforms: np.ndarray) -> np.ndarray:
    """``DStretch.draw(uniforms)``: root-to-leaves draws, shape (count, n - 3), rad.

    Parameters
    ----------
    sector_angles : ndarray, shape (n,)
        rad.
    below : ndarray, shape (2 n - 3, 2)
        ``DStretch.below``, rad.
    root_edge, parent, children
        :class:`TreeArrays`.
    uniforms : ndarray, shape (2 (n - 2) + 1, count)
        In ``[0, 1)``: the root, then per triangle in level order its two children.  The
        result is a transposed view of an edge-major array, like ``DStretch.draw``'s.
    """
    n, count = sector_angles.shape[0], uniforms.shape[1]
    edges = np.empty((below.shape[0], count))
    for e in range(n):
        edges[e, :] = sector_angles[e]
    for s in range(count):
        edges[root_edge, s] = _pick(below[root_edge, 0], below[root_edge, 1], uniforms[0, s])
    for t in range(parent.shape[0]):
        p, a, b = parent[t], children[t, 0], children[t, 1]
        lo1, hi1, lo2, hi2 = below[a, 0], below[a, 1], below[b, 0], below[b, 1]
        for s in range(count):
            edges[a, s], edges[b, s] = _children(edges[p, s], lo1, hi1, lo2, hi2,
                                                 uniforms[1 + 2 * t, s], uniforms[2 + 2 * t, s])
    return edges[n:].T


@_jit
def _draw_block(edges: np.ndarray, width: int, below: np.ndarray, root_edge: int,
                parent: np.ndarray, children: np.ndarray, state: np.ndarray) -> None:
    """Draws (rad) of ``width`` samples into ``edges`` (2 n - 3, >= width), sides set: from
    ``state`` the roots', then per triangle and sample its children's uniforms, if free."""
    lo, hi = below[root_edge, 0], below[root_edge, 1]
    for j in range(width):
        edges[root_edge, j] = _pick(lo, hi, uniform(state)) if lo < hi else lo
    s0, s1, s2, s3 = state[0], state[1], state[2], state[3]
    u1 = u2 = 0.0
    for t in range(parent.shape[0]):
        p, a, b = parent[t], children[t, 0], children[t, 1]
        lo1, hi1, lo2, hi2 = below[a, 0], below[a, 1], below[b, 0], below[b, 1]
        free1, free2 = lo1 < hi1, lo2 < hi2
        for j in range(width):
            if free1:
                u1, s0, s1, s2, s3 = step(s0, s1, s2, s3)
            if free2:
                u2, s0, s1, s2, s3 = step(s0, s1, s2, s3)
            edges[a, j], edges[b, j] = _children(edges[p, j], lo1, hi1, lo2, hi2, u1, u2)
    state[0], state[1], state[2], state[3] = s0, s1, s2, s3


@_jit
def draw_random(sector_angles: np.ndarray, below: np.ndarray, root_edge: int,
                parent: np.ndarray, children: np.ndarray, count: int, state: np.ndarray,
                centre: np.ndarray, pull: bool) -> np.ndarray:
    """Root-to-leaves draws, shape (count, n - 3), rad: the law of ``DStretch.draw`` of
    independent uniforms, drawn from ``state`` only for edges whose ``below`` interval is
    more than a point, ``BLOCK`` samples at a time (``_draw_block``, then their pulls).

    Parameters
    ----------
    sector_angles, below, root_edge, parent, children
        As for :func:`draw_levels`.
    count : int
    state : ndarray of uint64, shape (4,)
        :mod:`~fold_planner.simplex.compiled_random` state, advanced in place.
    centre : ndarray, shape (n - 3,)
        Chebyshev centre ``c``, rad: with ``pull``, each draw ``t`` gives ``c + u (t - c)``
        with one more uniform ``u`` (``sampling.sample_fast``); without, ``t``.
    """
    n, width = sector_angles.shape[0], max(1, min(BLOCK, count))
    dim, edges = below.shape[0] - n, np.empty((below.shape[0], width))
    out, pulls = np.empty((count, dim)), np.empty(width)
    for e in range(n):
        edges[e, :] = sector_angles[e]
    for first in range(0, count, width):
        block = min(width, count - first)
        _draw_block(edges, block, below, root_edge, parent, children, state)
        for j in range(block):
            pulls[j] = uniform(state) if pull else 1.0
        for k in range(dim):
            c = centre[k]
            for j in range(block):
                t = edges[n + k, j]
                out[first + j, k] = c + pulls[j] * (t - c) if pull else t
    return out
