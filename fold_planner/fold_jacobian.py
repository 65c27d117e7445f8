"""Fold angles of chosen creases from the tree's triangles alone, their exact Jacobian, and
the least-squares solver in DStretch that uses them.

The tree triangles that contain crease ``v`` form a fan round ``P[v]`` from the arc
towards ``P[v + 1]`` to the arc towards ``P[v - 1]``.  Triangle ``t = (i, j, k)``
(``i < j < k``, counter-clockwise) turns about ``+P[v]`` by ``s_t theta_t(v)``: its
interior angle at ``P[v]`` (``[0, pi]``, half-angle formula) times its sign
``s_t = sign(det[P[i], P[j], P[k]])`` (the rotation of ``(i, j, k)`` starting at ``v`` has
the same determinant).  The normals of panels ``v - 1`` and ``v`` are the tangents towards
``P[v - 1]`` and ``P[v + 1]`` turned by ``-pi / 2`` and ``+pi / 2``, so (DESIGN.md section 2)::

    rho[v] = wrap(pi - A[v]),    A[v] = sum over triangles t containing v of s_t theta_t(v).

No placement is needed.  An ear ``(v - 1, v, v + 1)`` gives ``rho[v] = pi - s theta``: its
sign is the sign of ``rho[v]``, and ``v`` is fully folded (``theta = 0``) exactly when the
ear is singular with its diagonal at ``|alpha[v - 1] - alpha[v]|``.  For a triangle with
sides ``a, b, c`` opposite the angles ``A, B, C`` (spherical law of cosines)::

    dA/da = sin a / (sin b sin c sin A),  dA/db = -cos C dA/da,  dA/dc = -cos B dA/da,

so a fold angle depends on the diagonals of the triangles at its crease only, and near a
singular triangle (``sin A -> 0``) like the square root of the slack.
"""

from typing import Callable, Optional, Sequence, Tuple

import numpy as np

from fold_planner.stretch import largest_ball


#: Half slacks (s - jk, s - ik, s - ij, pi - s) = sides (ij, jk, ik) @ _HALF_SLACKS + offset.
_HALF_SLACKS = 0.5 * np.array([[1.0, 1.0, -1.0, -1.0], [-1.0, 1.0, 1.0, -1.0],
                               [1.0, -1.0, 1.0, -1.0]])
_HALF_OFFSET = np.array([0.0, 0.0, 0.0, np.pi])
#: Half slack (rad) below which a triangle is exactly singular, as in ``apex_angle``; a
#: point with a slack up to twice that lies on a face.
_SNAP = 1e-12
ON_FACE = 2 * _SNAP
#: Slot of the side opposite vertex position q (sides are (i, j), (j, k), (i, k)).
_OPPOSITE_SIDE = np.array([1, 2, 0])
#: For angle position q and side slot s: the vertex at the far end of side s from q
#: (its angle is the one whose cosine multiplies dA/d(side)); -1 for the opposite side.
_FAR = np.array([[1, -1, 2], [0, 2, -1], [-1, 1, 0]])
#: Residual (rad) at which a local solve stops.
_CONVERGED = 1e-13
#: Iterations of one local solve.
_ITERATIONS = 60
#: A step leaves a face when its outward rate exceeds this fraction of its length.
_LEAVE = 1e-12
#: Outward rate (fraction of the step length) tolerated on a face a step is projected on.
_HELD = 1e-9
#: Fractions of the way to an interior point tried to escape from a face (see least_squares).
_ESCAPES = (1e-2, 1e-4, 1e-6, 1e-8)
#: Difference step of the finite-difference Hessian, rad.
_PROBE = 1e-7
#: Most repetitions of a step that beat its model.
_EXTRAPOLATIONS = 8
#: Levenberg-Marquardt damping: first, smallest and largest (then the solve stops).
_DAMPING = (1e-4, 1e-14, 1e8)


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angles (rad) wrapped into ``(-pi, pi]``, shape kept."""
    return np.pi - np.mod(np.pi - angle, 2 * np.pi)


def ear_pin(fold, crease: int, target: float) -> Optional[Tuple[int, float, int]]:
    """``(diagonal, value, ear)`` meeting ``|rho[crease]| = |target|`` (rad), or None (no ear)."""
    tree, n = fold.tree, fold.n
    before, after = (crease - 1) % n, (crease + 1) % n
    try:
        ear = tree.triangle_of(before, crease, after)
        edge = tree.edge_id(before, after)
    except KeyError:
        return None
    if edge < n:
        return None
    a, b = fold.sector_angles[before], fold.sector_angles[crease]
    if abs(target) == np.pi:
        value = abs(a - b)
    else:                                   # haversine law of cosines, theta = pi - |t|
        hav = np.sin(0.5 * (a - b)) ** 2 + np.sin(a) * np.sin(b) * np.cos(0.5 * abs(target)) ** 2
        value = 2.0 * np.arcsin(np.sqrt(min(hav, 1.0)))
    return edge - n, value, ear


class CreaseAngles:
    """Fold angles of some creases as functions of the shape parameters and signs.

    Parameters
    ----------
    fold : SingleVertexFold
    creases : sequence of int, length m
        Creases whose fold angles are wanted, in the order of the outputs.

    Attributes
    ----------
    triangles : ndarray of int, shape (T,)
        The tree triangles at the creases: only their signs matter.
    """

    def __init__(self, fold, creases: Sequence[int]) -> None:
        tree = fold.tree
        self.fold, self.n, self.dof = fold, tree.n, fold.dof
        self.creases = np.asarray(creases, dtype=int)
        # incidences (crease row, tree triangle, position of the crease in it), by crease
        self._row, self._tri, self._pos = np.nonzero(
            self.creases[:, None, None] == tree.triangles[None])
        self.triangles, local = np.unique(self._tri, return_inverse=True)
        self._local = local.reshape(-1)             # index of the triangle in self.triangles
        self._edges = tree.triangle_edges[self.triangles]
        self._sum = np.zeros((len(self._row), len(self.creases)))
        self._sum[np.arange(len(self._row)), self._row] = 1.0
        slot_edges = self._edges[self._local]                       # (K, 3)
        self._diag = slot_edges >= self.n
        self._flat = (self._row[:, None] * self.dof + slot_edges - self.n)[self._diag]

    def _lengths(self, beta: np.ndarray) -> np.ndarray:
        """Sides of the triangles, shape (..., T, 3): (i, j), (j, k), (i, k), rad."""
        return self.fold.stretch.lengths(beta)[..., self._edges]

    @staticmethod
    def _angles(sides: np.ndarray) -> np.ndarray:
        """Interior angles at ``i``, ``j``, ``k`` of triangles with these sides, rad.

        The half-angle formula of :func:`~fold_planner.spherical.apex_angle` for the
        three angles at once (they share the half slacks ``s - a`` .. ``pi - s``), with
        its snap: half slacks below ``_SNAP`` are 0, so a triangle that close to
        singular has angles of exactly 0 or pi.  Shape (..., 3) -> (..., 3).
        """
        half = sides @ _HALF_SLACKS + _HALF_OFFSET         # s - jk, s - ik, s - ij, pi - s
        sin = np.sin(np.where(half < _SNAP, 0.0, half))
        num = sin[..., [1, 0, 0]] * sin[..., [2, 2, 1]]
        return 2.0 * np.arctan2(np.sqrt(num), np.sqrt(sin[..., 3:] * sin[..., :3]))

    def fold_angles(self, beta: np.ndarray, signs: np.ndarray) -> np.ndarray:
        """Fold angles of the creases, rad in ``(-pi, pi]``.

        Parameters
        ----------
        beta : ndarray, shape (..., n - 3)
        signs : ndarray, shape (..., n - 2)

        Returns
        -------
        ndarray, shape (..., m)
        """
        angles = self._angles(self._lengths(beta))[..., self._local, self._pos]
        return wrap(np.pi - (np.asarray(signs)[..., self._tri] * angles) @ self._sum)

    def triangle_angles(self, beta: np.ndarray) -> np.ndarray:
        """Angle at its crease of each incidence (:meth:`incidences`), shape (..., K), rad."""
        return self._angles(self._lengths(beta))[..., self._local, self._pos]

    def incidences(self):
        """Per incidence ``(row in creases, tree triangle)``: two int arrays of shape (K,)."""
        return self._row, self._tri

    def linearise(self, beta: np.ndarray, signs: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
        """Fold angles and their derivatives with respect to the diagonals.

        Parameters
        ----------
        beta : ndarray, shape (n - 3,)
        signs : ndarray, shape (n - 2,)

        Returns
        -------
        rho : ndarray, shape (m,)
            Fold angles, rad in ``(-pi, pi]``.
        jacobian : ndarray, shape (m, n - 3)
            ``d rho[creases[k]] / d beta[d]``, rad / rad.  At a singular triangle (its
            angles snapped to exactly 0 or pi) the derivatives of its angles are
            one-sided and infinite; they are returned as 0.
        """
        sides = self._lengths(beta)
        angles = self._angles(sides)
        signs = np.asarray(signs, dtype=float)[self._tri]
        rho = wrap(np.pi - (signs * angles[self._local, self._pos]) @ self._sum)
        sin_side, sin_angle = np.sin(sides), np.sin(angles)
        opposite = sin_side[:, _OPPOSITE_SIDE]                       # (T, 3) per angle
        den = np.prod(sin_side, axis=-1)[:, None] / np.maximum(opposite, 1e-300) * sin_angle
        regular = (angles > 0.0) & (angles < np.pi) & (den > 0.0)
        rate = np.where(regular, opposite / np.where(regular, den, 1.0), 0.0)
        far = np.where(_FAR < 0, 0, _FAR)
        factor = np.where(_FAR < 0, 1.0, -np.cos(angles[:, far]))     # (T, 3, 3)
        partial = rate[:, :, None] * factor                           # dA_q / d(side s)
        values = -signs[:, None] * partial[self._local, self._pos]    # (K, 3)
        m = len(self.creases)
        flat = np.bincount(self._flat, weights=values[self._diag], minlength=m * self.dof)
        return rho, flat.reshape(m, self.dof)


def least_squares(residual: Callable, x: np.ndarray, a: np.ndarray, b: np.ndarray,
                  interior: Callable[[], Optional[np.ndarray]], patience: int = _ITERATIONS,
                  newton: bool = False) -> Tuple[np.ndarray, np.ndarray]:
    """Minimise ``|residual(x)|^2`` over ``{x : a x <= b}`` from a point of it.

    Levenberg-Marquardt with Moré's scaling; steps are projected on the faces they would
    leave and cut where they meet another (:func:`_step`): a minimum on a face is met
    exactly.  Near a singular triangle fold angles go like the square root of the slack,
    Gauss-Newton steps are too short and vanish on the face (the Jacobian reports the
    one-sided infinite slope as 0), so a step that beats its model is repeated while the
    cost drops, and when no step helps on a face the point moves a fraction
    ``_ESCAPES`` of the way to an interior point.

    Parameters
    ----------
    residual : callable
        ``x -> (r, J)``, shapes (m,) and (m, d).
    x : ndarray, shape (d,)
    a, b : ndarray, shapes (K, d) and (K,)
    interior : callable
        ``() -> ndarray of shape (d,)`` with every slack positive, or None (then no
        escapes); called only when an escape is tried.
    patience : int
        Give up when ``patience`` iterations have not halved the cost.
    newton : bool
        Use the Hessian of the cost (finite differences of the exact gradient) instead
        of Gauss-Newton's: for minima with large residuals (unreachable targets), where
        Gauss-Newton zig-zags along curved valleys.

    Returns
    -------
    x : ndarray, shape (d,)
    r : ndarray, shape (m,)
    """
    r, jac = residual(x)
    if not len(x):
        return x, r
    cost, damping, escape = float(r @ r), _DAMPING[0], True
    history, norms = [cost], np.zeros(len(x))
    for _ in range(_ITERATIONS):
        if np.max(np.abs(r), initial=0.0) <= _CONVERGED or damping > _DAMPING[2] \
                or (len(history) > patience and cost > 0.5 * history[-patience - 1]):
            break
        norms = np.maximum(norms, np.sqrt(np.sum(jac * jac, axis=0)))
        better, moved = _iterate(residual, (x, r, jac, cost), a, b, damping, norms,
                                 interior if escape else lambda: None, newton)
        escape = better is not None             # escapes from one point are tried once
        if better is None:
            if not moved:
                break
            damping *= 10.0
        else:
            stalled = cost - better[3] <= 1e-14 * cost
            x, r, jac, cost = better
            damping = max(damping * 0.1, _DAMPING[1])
            if stalled:
                break
        history.append(cost)
    return x, r


def _iterate(residual: Callable, here: Tuple, a: np.ndarray, b: np.ndarray, damping: float,
             norms: np.ndarray, interior: Callable, newton: bool):
    """One iteration from ``here = (x, r, J, cost)``: ``(better point or None, moved)``.

    Tries the Newton step (when ``newton``), then the Gauss-Newton step, then escapes
    from a face; a Gauss-Newton step that beats its model is extrapolated.  ``moved``
    is False when no step could move at all.
    """
    x, r, jac, cost = here
    slack = b - a @ x
    step = _step(r, jac, a, slack, damping, norms)
    steps = [step]
    if newton:
        hess = _hessian(residual, x, r, jac, a, slack, np.flatnonzero(norms))
        steps.insert(0, _step(r, jac, a, slack, damping, norms, hess))
    moved = any(np.any(s) for s in steps)
    better = _lower(residual, [x + s for s in steps if np.any(s)], cost)
    if better is None and np.min(slack) <= ON_FACE and interior() is not None:
        better = _lower(residual, [x + f * (interior() - x) for f in _ESCAPES], cost)
        return better, moved or better is not None
    model = r + jac @ step
    if better is not None and np.array_equal(better[0], x + step) \
            and cost - better[3] > 2.0 * (cost - float(model @ model)):
        better = _extrapolate(residual, better, step, a, b)
    return better, moved


def _lower(residual: Callable, points, cost: float):
    """The first of ``points`` whose cost is below ``cost``: ``(x, r, J, cost)``, or None."""
    for x in points:
        r, jac = residual(x)
        value = float(r @ r)
        if value < cost:
            return x, r, jac, value
    return None


def _extrapolate(residual: Callable, best, step: np.ndarray, a: np.ndarray, b: np.ndarray):
    """Repeat ``step`` from ``best = (x, r, J, cost)``, doubling it, while the cost drops."""
    for _ in range(_EXTRAPOLATIONS):
        x = best[0]
        rate = a @ step
        ahead = rate > 0.0
        cut = min(1.0, np.min(np.maximum(b - a @ x, 0.0)[ahead] / rate[ahead], initial=1.0))
        better = _lower(residual, [x + cut * step], best[3]) if cut > 0.0 else None
        if better is None:
            break
        best, step = better, 2.0 * step
        if cut < 1.0:
            break
    return best


def _step(r: np.ndarray, jac: np.ndarray, a: np.ndarray, slack: np.ndarray, damping: float,
          norms: np.ndarray, hess: Optional[np.ndarray] = None) -> np.ndarray:
    """One damped Gauss-Newton (or Newton) step inside ``{step : a step <= slack}``.

    Coordinate ``j`` is scaled by ``norms[j]``, the largest norm its Jacobian column has
    had (Moré).  Faces the point is on (slack <= ``ON_FACE``) that the step would leave
    join a working set and the step is recomputed in their null space; it is then cut
    at the first other face it meets.  Shapes: ``r`` (m,), ``jac`` (m, d), ``a`` (K, d),
    ``slack`` (K,), ``norms`` (d,), ``hess`` (d, d) the Hessian of ``|r|^2 / 2`` (None:
    Gauss-Newton's ``J^T J``; with it the step moves only the coordinates the residuals
    use and those sharing a face with them); returns (d,).
    """
    m, d = jac.shape
    face = np.flatnonzero(slack <= ON_FACE)
    cols = np.arange(d)                 # Newton: the used coordinates and their faces' others
    if hess is not None:
        used = norms > 0.0
        cols = np.flatnonzero(used | np.any(a[face][np.any(a[face][:, used] != 0, 1)] != 0, 0))
    scale = 1.0 / np.maximum(norms[cols], 1e-6 * max(float(norms.max()), 1e-150))
    scaled, rows = jac[:, cols] * scale, a[:, cols] * scale
    if hess is not None:
        hess = hess[np.ix_(cols, cols)] * scale * scale[:, None]
    active = np.zeros(len(face), dtype=bool)
    basis = None                                  # of the null space of the active faces
    for _ in range(len(face) + 1):
        jp = scaled if basis is None else scaled @ basis
        if hess is None:
            du = -jp.T @ np.linalg.solve(jp @ jp.T + damping * np.eye(m), r)
        else:
            du = _newton(hess if basis is None else basis.T @ hess @ basis, jp.T @ r, damping)
        step = np.zeros(d)
        step[cols] = scale * (du if basis is None else basis @ du)
        leaving = (a[face] @ step > _LEAVE * np.linalg.norm(step)) & ~active
        if not leaving.any():
            break
        active |= leaving
        basis = _null_space(rows[face[active]])
    rate = a @ step
    ahead = rate > _LEAVE * np.linalg.norm(step)
    ahead[face[active]] &= rate[face[active]] > _HELD * np.linalg.norm(step)
    cut = np.min(np.maximum(slack[ahead], 0.0) / rate[ahead], initial=1.0)
    return min(cut, 1.0) * step


def _newton(hess: np.ndarray, grad: np.ndarray, damping: float) -> np.ndarray:
    """Minimiser of ``grad . p + p . (hess + shift I) p / 2``, shift >= damping (k,)."""
    if not len(grad):
        return grad
    lowest = float(np.linalg.eigvalsh(hess)[0])
    shift = damping + max(0.0, -lowest) + 1e-12 * max(1.0, float(np.abs(hess).max()))
    return -np.linalg.solve(hess + shift * np.eye(len(grad)), grad)


def _hessian(residual: Callable, x: np.ndarray, r: np.ndarray, jac: np.ndarray,
             a: np.ndarray, slack: np.ndarray, used: np.ndarray) -> np.ndarray:
    """Hessian of ``|r|^2 / 2`` by one-sided differences of its exact gradient ``J^T r``.

    Only coordinates in ``used`` (those the residuals depend on) are differenced, each
    towards a side inside ``{x : a x <= b}`` (``slack = b - a x``; across a face fold
    angles are snapped flat); one blocked both ways keeps ``J^T J``.  Shape (d, d).
    """
    grad = jac.T @ r
    hess = jac.T @ jac
    for j in used:
        for probe in (_PROBE, -_PROBE):
            if np.all(a[:, j] * probe <= np.maximum(slack, 0.0)):
                moved = x.copy()
                moved[j] += probe
                r_j, jac_j = residual(moved)
                hess[:, j] = (jac_j.T @ r_j - grad) / probe
                break
    return 0.5 * (hess + hess.T)


def _null_space(rows: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the null space of ``rows`` (k, d), shape (d, d - rank)."""
    _, singular, vt = np.linalg.svd(rows)
    rank = int(np.sum(singular > 1e-10 * singular[0]))
    return vt[rank:].T


def chebyshev_centre(a: np.ndarray, b: np.ndarray) -> Optional[np.ndarray]:
    """Centre of the largest ball in ``{y : a y <= b}`` (HiGHS LP), or None if it is flat."""
    centre, radius = largest_ball(a, b, max_radius=1.0)
    return centre if radius > 1e-9 else None
