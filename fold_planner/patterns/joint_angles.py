"""Loop closure in fold angles, the way public rigid-origami solvers write it: one unknown
fold angle per crease, closure at every interior vertex in the Belcastro-Hull form
``prod_i R_x(rho_i) R_z(alpha_i) = I`` (three equations per vertex: the skew part of the
product, which a rotation by pi also zeroes), a sparse Jacobian, damped Newton steps by
LSMR.  It reports what it finds honestly: the full closure ``|M - I|``, whether the
assignment holds, and whether the three-equation closure was a false one.

The package uses it only to find starts (:mod:`~fold_planner.patterns.pattern_solve`), which
every vertex's DStretch then makes exact; ``bench/pattern_bench.py`` times it as the
baseline.
"""

from typing import Dict

import numpy as np
import scipy.sparse
import scipy.sparse.linalg

from fold_planner.patterns.bounded_lm import bounded_least_squares
from fold_planner.patterns.crease_pattern import CreasePattern
from fold_planner.patterns.pattern_kinematics import rotation

_KX = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
_X, _Z = np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])


def _rx(angle: np.ndarray) -> np.ndarray:
    return rotation(_X, angle)


def _rz(angle: np.ndarray) -> np.ndarray:
    return rotation(_Z, angle)


def _axial(a: np.ndarray) -> np.ndarray:
    """The axial vector of the skew part of 3x3 matrices (..., 3, 3) -> (..., 3)."""
    return np.stack([a[..., 2, 1] - a[..., 1, 2], a[..., 0, 2] - a[..., 2, 0],
                     a[..., 1, 0] - a[..., 0, 1]], axis=-1) / 2


def _skew(m: np.ndarray, dm: np.ndarray):
    """The skew part of M (V, 3) and its derivatives (V, n, 3)."""
    return _axial(m), _axial(dm)


def _entries(m: np.ndarray, dm: np.ndarray):
    """``M - I`` (V, 9) and its derivatives (V, n, 9)."""
    return (m - np.eye(3)).reshape(len(m), 9), dm.reshape(dm.shape[:2] + (9,))


class JointAngleSolver:
    """Damped Newton on the crease angles of ``pattern`` (vertices grouped by degree, every
    group evaluated in one numpy pass)."""

    def __init__(self, pattern: CreasePattern) -> None:
        self.pattern = pattern
        self.column = {int(e): k for k, e in enumerate(pattern.creases)}
        self.groups = {}
        for v in pattern.vertices:
            self.groups.setdefault(v.fold.n, []).append(v)
        self.layout = {n: (np.array([[self.column[int(e)] for e in v.edges] for v in vs]),
                           np.array([v.fold.sector_angles for v in vs]))
                       for n, vs in self.groups.items()}

    def products(self, rho: np.ndarray, n: int):
        """Per vertex of degree n: the loop product M (V, 3, 3) and dM/drho_i (V, n, 3, 3)."""
        cols, alpha = self.layout[n]
        steps = _rx(rho[cols]) @ _rz(alpha)                        # (V, n, 3, 3)
        prefix = [np.broadcast_to(np.eye(3), steps.shape[:1] + (3, 3))]
        for i in range(n):
            prefix.append(prefix[-1] @ steps[:, i])
        suffix = [np.broadcast_to(np.eye(3), steps.shape[:1] + (3, 3))]
        for i in reversed(range(n)):
            suffix.insert(0, steps[:, i] @ suffix[0])
        turn = _rx(rho[cols]) @ _KX @ _rz(alpha)                    # d step_i / d rho_i
        deriv = np.stack([prefix[i] @ turn[:, i] @ suffix[i + 1] for i in range(n)], axis=1)
        return prefix[-1], deriv

    def _stacked(self, rho: np.ndarray, free: np.ndarray, entries):
        """Every vertex's ``entries(M, dM) -> (values (V, k), derivatives (V, n, k))``
        stacked, and their sparse Jacobian in the crease angles ``free``."""
        values, rows, cols, data, at = [], [], [], [], 0
        where = np.full(len(rho), -1)
        where[free] = np.arange(len(free))
        for n in self.layout:
            value, deriv = entries(*self.products(rho, n))
            count, k = value.shape
            values.append(value.ravel())
            c = where[self.layout[n][0]]                                     # (V, n)
            r = at + k * np.arange(count)[:, None, None] + np.arange(k)[None, None, :]
            keep = np.broadcast_to((c >= 0)[..., None], deriv.shape)
            rows.append(np.broadcast_to(r, deriv.shape)[keep])
            cols.append(np.broadcast_to(c[..., None], deriv.shape)[keep])
            data.append(deriv[keep])
            at += k * count
        jac = scipy.sparse.csr_matrix((np.concatenate(data), (np.concatenate(rows),
                                                              np.concatenate(cols))),
                                      shape=(at, len(free)))
        return np.concatenate(values), jac

    def residual(self, rho: np.ndarray, free: np.ndarray):
        """Skew parts of every loop product (3 per vertex) and their Jacobian in ``free``."""
        return self._stacked(rho, free, _skew)

    def full_residual(self, rho: np.ndarray, free: np.ndarray):
        """Every entry of ``M - I`` (9 per vertex: zero only at a true closure, never at a
        rotation by pi) and their Jacobian in ``free``."""
        return self._stacked(rho, free, _entries)

    def closure(self, rho: np.ndarray) -> float:
        """Largest ``|M - I|`` entry over the vertices (the true closure)."""
        return max((float(np.abs(self.products(rho, n)[0] - np.eye(3)).max())
                    for n in self.layout), default=0.0)

    def bounded(self, driven: Dict[int, float], start: np.ndarray,
                evaluations: int = 60, weight: float = 0.0) -> np.ndarray:
        """Least squares on every entry of ``M - I`` (:meth:`full_residual`) from ``start``
        with the driven creases (FOLD edge -> rad) held and every other crease kept on its
        assignment's side (M in [-pi, 0], V in [0, pi], U in [-pi, pi]): the crease angles
        (rad) after at most ``evaluations`` steps
        (:func:`~fold_planner.patterns.bounded_lm.bounded_least_squares`).
        ``weight`` > 0 adds ``weight * (rho - start)`` to the residuals (a pull towards the
        start, which keeps a path on its branch)."""
        rho = np.array(start, dtype=float)
        fixed = np.array([self.column[e] for e in driven], dtype=int)
        rho[fixed] = list(driven.values())
        free = np.setdiff1d(np.arange(len(rho)), fixed)
        letters = self.pattern.doc.edges_assignment[self.pattern.creases][free]
        low = np.where(letters == 'V', 0.0, -np.pi)
        high = np.where(letters == 'M', 0.0, np.pi)
        anchor = np.clip(rho[free], low, high)
        near = weight * scipy.sparse.identity(len(free), format='csr')

        def at(x: np.ndarray) -> np.ndarray:
            out = rho.copy()
            out[free] = x
            return out

        def both(x: np.ndarray):
            r, jac = self.full_residual(at(x), free)
            if weight:
                r = np.concatenate([r, weight * (x - anchor)])
                jac = scipy.sparse.vstack([jac, near], format='csr')
            return r, jac
        return at(bounded_least_squares(both, anchor, low, high, evaluations))

    def solve(self, driven: Dict[int, float], tolerance: float = 1e-10,
              iterations: int = 200, start: np.ndarray = None) -> Dict[str, object]:
        """Newton from ``start`` (default: flat) with the driven creases (FOLD edge -> rad)
        held: the crease angles and what they are worth."""
        rho = np.zeros(len(self.column)) if start is None else np.array(start, dtype=float)
        fixed = np.array([self.column[e] for e in driven], dtype=int)
        rho[fixed] = list(driven.values())
        free = np.setdiff1d(np.arange(len(rho)), fixed)
        damping = 1e-3
        r, jac = self.residual(rho, free)
        done = 0
        for done in range(1, iterations + 1):
            if np.abs(r).max(initial=0.0) <= tolerance:
                break
            step = scipy.sparse.linalg.lsmr(jac, -r, damp=damping, atol=1e-14, btol=1e-14)[0]
            trial = rho.copy()
            trial[free] += step
            r_new, jac_new = self.residual(trial, free)
            if r_new @ r_new < r @ r:
                rho, r, jac, damping = trial, r_new, jac_new, max(damping * 0.3, 1e-12)
            else:
                damping *= 10.0
        letters = self.pattern.doc.edges_assignment[self.pattern.creases]
        kept = bool(np.all(rho[letters == 'M'] <= 1e-9) and np.all(rho[letters == 'V'] >= -1e-9))
        true = self.closure(rho)
        return {'fold_angles': rho, 'iterations': done, 'equations': len(r),
                'skew_residual': float(np.abs(r).max(initial=0.0)), 'closure': true,
                'false_closure': bool(np.abs(r).max(initial=0.0) <= tolerance < true),
                'assignment_kept': kept}
