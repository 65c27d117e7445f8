"""Second-order folding directions at the flat state: where a flat pattern can start to
fold, to second order, and the start from flat it gives.

At a flat interior vertex with crease directions ``c_i = (cos phi_i, sin phi_i, 0)`` (in
the Belcastro-Hull order of :class:`~fold_planner.patterns.joint_angles.JointAngleSolver`)
the loop product of fold angles ``rho`` is ``prod_i R(c_i, rho_i)``, whose rotation vector
is, by the Baker-Campbell-Hausdorff series,

    sum_i rho_i c_i + 1/2 sum_{i<j} rho_i rho_j (c_i x c_j) + O(|rho|^3).

The ``c_i`` lie in the plane, so ``c_i x c_j = sin(phi_j - phi_i) z``: to second order
closure is two linear equations in the plane, ``sum_i rho_i c_i = 0``, and one quadratic
equation out of it, ``sum_{i<j} rho_i rho_j sin(phi_j - phi_i) = 0`` (first-order motions
of a flat pattern are not enough: these quadrics are what lock a Miura-ori with a wrong
assignment, and what random starts near flat miss on a large tessellation).  A direction
``u`` meeting both at every vertex, on every crease's side of its assignment, with the
driven creases at their goal angles, is a start whose closure is third order in the fold:
a 6x6 waterbomb tessellation's first step (0.05 rad) closes to about 2e-5 from it, where
random starts stall at 1e-4 or worse.
"""

from typing import Dict, Optional

import numpy as np
import scipy.sparse

from fold_planner.patterns.bounded_lm import trf
from fold_planner.patterns.joint_angles import JointAngleSolver
from fold_planner.simplex.sampling import random_signs

#: Largest equation residual (fold angles scaled to a largest driven angle of 1) of a
#: direction that counts as meeting the second-order conditions.
MET = 1e-10
#: Random starts of a direction solve (a cone of few dimensions, a Miura-ori's ray, has
#: bound-pinned minima that some starts fall into), and its evaluations: scipy's ``trf``,
#: exact steps up to ``DENSE`` unknowns, LSMR beyond (the reflective steps keep away from
#: the bounds, where projected Levenberg-Marquardt stalled).  With LSMR a start that
#: converges does so in 12-17 evaluations (to a cost of 1e-29, on waterbomb 8x8 and 10x10
#: and a Miura-ori of 22x22 panels) and one that does not takes all it is given (2.5 s for
#: 40 on the 10x10): 6 starts of 20 found 18 of 20 directions there, 4 of 40 found 16.
TRIES, DENSE = 6, 150
EVALUATIONS = {True: 200, False: 20}


class FlatCone:
    """The second-order conditions of a pattern's flat state (see the module docstring),
    in the crease columns of ``solver`` (:class:`JointAngleSolver`)."""

    def __init__(self, solver: JointAngleSolver) -> None:
        pattern = solver.pattern
        self.creases = len(solver.column)
        self.letters = pattern.doc.edges_assignment[pattern.creases]
        self.column = solver.column
        self._groups = []              # per degree: columns (V, n), sin(phi_j - phi_i) (V, n, n)
        rows, cols, values, count = [], [], [], 0
        for at, alpha in solver.layout.values():
            phi = np.concatenate([np.zeros((len(at), 1)), np.cumsum(alpha[:, :-1], axis=1)],
                                 axis=1)
            self._groups.append((at, np.triu(np.sin(phi[:, None, :] - phi[:, :, None]), 1)))
            row = 2 * (count + np.arange(len(at)))[:, None]
            rows += [np.broadcast_to(row, at.shape).ravel(),
                     np.broadcast_to(row + 1, at.shape).ravel()]
            cols += [at.ravel(), at.ravel()]
            values += [np.cos(phi).ravel(), np.sin(phi).ravel()]
            count += len(at)
        self.vertices = count
        self._linear = scipy.sparse.csr_matrix(
            (np.concatenate(values), (np.concatenate(rows), np.concatenate(cols))),
            shape=(2 * self.vertices, self.creases)) if rows else \
            scipy.sparse.csr_matrix((0, self.creases))
        self._seen = np.unique(np.concatenate(cols)) if cols else np.zeros(0, dtype=int)

    def residual(self, u: np.ndarray):
        """The in-plane equations (2 per vertex) then the quadrics (1 per vertex) at fold
        angles ``u`` (C,), and their Jacobian (3V, C) (scipy.sparse)."""
        quad, rows, cols, values = [], [], [], []
        at_row = 0
        for at, sines in self._groups:
            x = u[at]                                                       # (V, n)
            quad.append(np.einsum('vi,vij,vj->v', x, sines, x))
            grad = np.einsum('vij,vj->vi', sines + sines.transpose(0, 2, 1), x)
            rows.append(np.broadcast_to(at_row + np.arange(len(at))[:, None], at.shape).ravel())
            cols.append(at.ravel())
            values.append(grad.ravel())
            at_row += len(at)
        quadric = scipy.sparse.csr_matrix(
            (np.concatenate(values), (np.concatenate(rows), np.concatenate(cols))),
            shape=(self.vertices, self.creases)) if values else \
            scipy.sparse.csr_matrix((0, self.creases))
        r = np.concatenate([self._linear @ u] + quad)
        return r, scipy.sparse.vstack([self._linear, quadric], format='csr')

    def direction(self, driven: Dict[int, float], rng: np.random.Generator
                  ) -> Optional[np.ndarray]:
        """Fold angles (C,) rad meeting the second-order conditions with the ``driven``
        creases (FOLD edge -> rad) at their angles and every other crease of an interior
        vertex on its assignment's side (creases of no interior vertex at 0), from up to
        ``TRIES`` random starts; None when none meets them (``MET``)."""
        scale = max((abs(a) for a in driven.values()), default=0.0)
        if not scale or not self.vertices:
            return None
        fixed = np.array([self.column[e] for e in driven], dtype=int)
        u = np.zeros(self.creases)
        u[fixed] = np.array(list(driven.values())) / scale
        free = np.setdiff1d(self._seen, fixed)
        reach = np.pi / scale                                   # |rho| <= pi
        letters = self.letters[free]
        low = np.where(letters == 'V', 0.0, -reach)
        high = np.where(letters == 'M', 0.0, reach)
        side = np.where(letters == 'M', -1.0, np.where(letters == 'V', 1.0, random_signs(
            rng, letters.shape).astype(float)))

        def place(x: np.ndarray) -> np.ndarray:
            out = u.copy()
            out[free] = x
            return out

        def both(x: np.ndarray):
            r, jac = self.residual(place(x))
            return r, jac[:, free]
        small = len(free) <= DENSE
        for _ in range(TRIES):
            x = trf(both, side * rng.uniform(0.0, 1.0, len(free)), low, high,
                    EVALUATIONS[small], exact=small)
            if np.max(np.abs(both(x)[0]), initial=0.0) <= MET:
                return scale * place(x)
        return None
