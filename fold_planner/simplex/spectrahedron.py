"""Spectrahedra: DStretch of a tree of tetrahedra, convex in squared lengths.

The set is ``{y : G_k(y) PSD for every block k, lo <= y <= hi}`` with 3x3 blocks
``G_k(y) = C_k + sum_l y[v_kl] B_kl`` affine in ``y`` (DESIGN.md section 3: the Gram matrix
of a tetrahedron is affine in its squared edge lengths).  It is convex, so the engine needs
only three things of it, all computed here without a general SDP solver:

- the *analytic centre* (the maximiser of ``sum log det G_k + sum log`` of the box slacks),
  found by damped Newton from a strictly feasible point that a phase-I problem finds
  (``G_k(y) + s I`` PSD, ``s`` minimised);
- *extreme values* of a linear function (the exact range of every parameter), by the
  barrier method from the centre; the duality gap ``nu / w`` of the central path bounds
  the error of each end (``nu`` = 3 per block plus 1 per finite box side);
- the *chord* of a line through an interior point: ``G + s D`` is PSD iff
  ``1 + s mu >= 0`` for the eigenvalues ``mu`` of ``G^{-1/2} D G^{-1/2}``, exact.

Values are in the caller's units divided by ``scale`` (so that one tolerance serves every
size).
"""

from typing import Optional, Tuple

import numpy as np

from fold_planner import budget
from fold_planner.tolerances import TOLERANCE

#: Duality gap (in units of ``scale``) at which an extreme value is final.
GAP = 1e-10
#: Newton decrement squared below which a centring step is final; a decrement below 1e-6
#: that no longer halves is the floor of rounding (the gradient is a difference of terms
#: that grow with the barrier weight), final too.
CENTRED = 1e-14


class Spectrahedron:
    """A convex body of 3x3 linear matrix inequalities and a box.

    Parameters
    ----------
    constant : ndarray, shape (K, 3, 3)
        ``C_k``.
    basis : ndarray, shape (K, L, 3, 3)
        ``B_kl``.
    variables : ndarray of int, shape (K, L)
        Index ``v_kl`` of the variable ``B_kl`` multiplies, -1 for none.
    lo, hi : ndarray, shape (p,)
        Box; ``-inf`` / ``inf`` for no bound.  The body must be bounded.
    """

    def __init__(self, constant: np.ndarray, basis: np.ndarray, variables: np.ndarray,
                 lo: np.ndarray, hi: np.ndarray) -> None:
        self.constant, self.basis = constant, basis
        self.variables, self.lo, self.hi = variables, lo, hi
        self.p = len(lo)
        pair = (variables[:, :, None] >= 0) & (variables[:, None, :] >= 0)
        self._pair = pair
        self._flat = (variables[:, :, None] * self.p + variables[:, None, :])[pair]
        self._used = variables >= 0
        self.nu = 3 * len(constant) + int(np.isfinite(lo).sum() + np.isfinite(hi).sum())

    def matrices(self, y: np.ndarray) -> np.ndarray:
        """``G_k(y)``, shape (..., K, 3, 3), for points ``y`` of shape (..., p)."""
        return self.constant + self.linear(y)

    def linear(self, d: np.ndarray) -> np.ndarray:
        """The linear part ``sum_l d[v_kl] B_kl``, shape (..., K, 3, 3)."""
        padded = np.concatenate([d, np.zeros(d.shape[:-1] + (1,))], axis=-1)
        return np.einsum('...kl,klab->...kab', padded[..., self.variables], self.basis)

    def least(self, y: np.ndarray) -> np.ndarray:
        """Least eigenvalue of every block, shape (..., K): ``>= 0`` on the body."""
        return np.linalg.eigvalsh(self.matrices(y))[..., 0]

    def _value(self, z: np.ndarray) -> float:
        """The barrier ``-sum log det G_k - sum log`` (box slacks), inf outside."""
        lam = np.linalg.eigvalsh(self.matrices(z))
        below, above = z - self.lo, self.hi - z
        if np.any(lam <= 0) or np.any(below <= 0) or np.any(above <= 0):
            return np.inf
        box = np.log(below[np.isfinite(below)]).sum() + np.log(above[np.isfinite(above)]).sum()
        return float(-np.log(lam).sum() - box)

    def _derivatives(self, z: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Gradient (p,) and Hessian (p, p) of the barrier at an interior ``z``."""
        m = np.linalg.inv(self.matrices(z))[:, None] @ self.basis      # (K, L, 3, 3)
        grad = np.bincount(self.variables[self._used], -np.einsum('klii->kl', m)[self._used],
                           minlength=self.p)
        local = np.einsum('klab,kjba->klj', m, m)[self._pair]
        hess = np.bincount(self._flat, local, minlength=self.p * self.p).reshape(self.p, self.p)
        below, above = z - self.lo, self.hi - z
        grad += -1.0 / below + 1.0 / above
        hess[np.diag_indices(self.p)] += 1.0 / below ** 2 + 1.0 / above ** 2
        return grad, hess

    def newton(self, z: np.ndarray, cost: np.ndarray, iterations: int = 100) -> np.ndarray:
        """Minimise ``cost @ z + barrier(z)`` from an interior ``z`` by damped Newton steps
        ``1 / (1 + lambda)`` of the Newton step (``lambda^2`` the decrement): the barrier is
        self-concordant, so each stays inside the Dikin ellipsoid (feasible) and decreases
        the objective, with no function values (whose rounding grows with ``cost``)."""
        last = np.inf
        for _ in range(iterations):
            budget.check()
            grad, hess = self._derivatives(z)
            grad = grad + cost
            try:
                step = -np.linalg.solve(hess, grad)
            except np.linalg.LinAlgError:
                step = -np.linalg.lstsq(hess, grad, rcond=None)[0]
            decrement = float(-grad @ step)
            if not decrement > CENTRED or (decrement < 1e-6 and decrement > 0.5 * last):
                break                          # centred, or at the floor of rounding
            last = decrement
            t = 1.0 / (1.0 + np.sqrt(decrement)) if decrement > 0.0625 else 1.0
            while not np.isfinite(self._value(z + t * step)) and t > 1e-12:
                t *= 0.5                               # rounding at the boundary only
            z = z + t * step
        return z

    def feasible_start(self, guess: np.ndarray) -> Tuple[Optional[np.ndarray], float]:
        """A strictly feasible point from ``guess`` (phase I), or None, and the least ``s``
        with ``G_k(y) + s I`` PSD found (``> 0``: empty; about 0: no interior)."""
        if self.p == 0:                               # one point: a rigid structure
            s = -float(self.least(np.zeros(0)).min())
            return (np.zeros(0) if s <= TOLERANCE else None), s
        k = len(self.constant)
        eye = np.broadcast_to(np.eye(3), (k, 1, 3, 3))
        lifted = Spectrahedron(self.constant, np.concatenate([self.basis, eye], axis=1),
                               np.concatenate([self.variables, np.full((k, 1), self.p)], 1),
                               np.r_[self.lo, -1.0], np.r_[self.hi, np.inf])
        s0 = max(0.0, -float(lifted.least(np.r_[guess, 0.0]).min())) + 1.0
        z, cost = np.r_[guess, s0], np.r_[np.zeros(self.p), 1.0]
        for w in 10.0 ** np.arange(0, 16):
            z = lifted.newton(z, w * cost)
            if z[-1] < -1e-6 or lifted.nu / w < GAP:
                break
        return (z[:-1] if z[-1] < 0 else None), float(z[-1])

    def extreme(self, centre: np.ndarray, cost: np.ndarray) -> np.ndarray:
        """The point of the body minimising ``cost @ y`` (within ``GAP``), from ``centre``."""
        z = centre
        for w in 10.0 ** np.arange(0, 20):
            z = self.newton(z, w * cost)
            if self.nu / w < GAP:
                break
        return z

    def chord(self, y: np.ndarray, d: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Where the lines ``y + s d`` (interior points ``y`` and directions ``d``, shape
        (n, p)) leave the body: ``(s_lo, s_hi)``, each shape (n,)."""
        lam, q = np.linalg.eigh(self.matrices(y))
        half = q / np.sqrt(np.maximum(lam, 1e-300))[..., None, :]
        mu = np.linalg.eigvalsh(np.swapaxes(half, -1, -2) @ self.linear(d) @ half)
        with np.errstate(divide='ignore'):
            hi = np.where(mu < 0, -1.0 / mu, np.inf).min(axis=(-1, -2))
            lo = np.where(mu > 0, -1.0 / mu, -np.inf).max(axis=(-1, -2))
            up, down = (self.hi - y) / d, (self.lo - y) / d
        hi = np.minimum(hi, np.where(d > 0, up, np.where(d < 0, down, np.inf)).min(axis=-1))
        lo = np.maximum(lo, np.where(d > 0, down, np.where(d < 0, up, -np.inf)).max(axis=-1))
        return lo, hi
