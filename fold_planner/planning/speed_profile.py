"""Rest-to-rest timing of path segments, and the spline a trajectory controller fits.

The points of all segments are handled at once, concatenated (a waypoint is the last point
of one segment and the first of the next).  Each segment is at rest at both ends.  The
path parameter is the joint-space arc length ``s`` (rad, chord lengths of the fold angles),
so that ``q' = dq/ds`` is a unit tangent and ``q'' = d2q/ds2`` the curvature of the
crease-angle path, at regular and singular ends alike.  The speed ``x = (ds/dt)^2``:

1. Caps: ``|q' ds/dt| <= v_max`` bounds ``x``, and so does reserving ``CURVATURE_SHARE``
   of ``a_max`` for the curvature term ``q'' x``.  The tangential term ``q' d2s/dt2``
   (``d2s/dt2 = dx/ds / 2``) gets the rest, separately when speeding up and when slowing
   down: a crease is only charged for the curvature that works against it, at the largest
   ``x`` the scan can reach (a first scan with the whole of ``a_max``).
2. A jerk-limited start and stop: ``x <= C s^(4/3)`` from each rest point (fold angles
   cubic in time), tangent to the tangential limit ``JERK_POINTS`` points in.
3. The largest ``x`` under all of these is a min-plus recursion, solved in closed form
   with ``np.minimum.accumulate`` forwards and backwards (no per-point Python loop).
4. Smoothing: where the speed switches from rising to falling, or meets a cap, the
   acceleration jumps.  ``x / C s^(4/3)`` (1 at rest) is eroded, then averaged over
   ``2 SMOOTHING + 1`` points, which keeps ``x`` below its old values and turns every jump
   into a ramp over a few points.

joint_trajectory_controller (ros2_control) interpolates between points with a quintic
through positions, velocities and accelerations at both ends, or a cubic through positions
and velocities when no accelerations are given.  The velocities and accelerations of the
points are therefore those of a C2 cubic spline through the positions at the points' times:
both of the controller's polynomials reproduce it on every inner interval.  On the first
interval it is ``q0 + (q1 - q0) tau^3`` (velocity ``3 (q1 - q0) / h`` at the second
point), so it leaves rest with zero acceleration, and the same backwards on the last.  The
peaks of these polynomials are found in closed form; where one exceeds a limit, the
segment's clock is slowed by ``lambda``, which scales its velocities by ``1 / lambda`` and
accelerations by ``1 / lambda^2`` exactly.
"""

from typing import Callable, NamedTuple, Tuple

import numpy as np
from scipy.linalg import solve_banded

#: Share of the acceleration limit reserved for the curvature term ``q'' x``.
CURVATURE_SHARE = 0.5
#: Points over which the speed leaves rest with a jerk-limited (cubic) start.
JERK_POINTS = 1
#: Half-width of the smoothing window, points.
SMOOTHING = 1
#: Shortest time between two points of a segment, s: a nanosecond, the resolution of a ROS
#: Duration, so that times stay strictly increasing there too.  It binds only where the fold
#: angles hardly move (a step of 1e-4 rad at 1e3 rad/s takes 1e-7 s).
MIN_INTERVAL = 1e-9


class Layout(NamedTuple):
    """Where the segments lie among M concatenated points (every segment >= 5 points)."""

    first: np.ndarray       #: (K,) index of each segment's first point
    last: np.ndarray        #: (K,) index of its last point
    segment: np.ndarray     #: (M,) segment of every point
    joint: np.ndarray       #: (M - 1,) bool: the interval from one segment to the next

    @classmethod
    def of(cls, counts: np.ndarray) -> 'Layout':
        """The layout of consecutive segments of ``counts`` (K,) points."""
        counts = np.asarray(counts)
        last = np.cumsum(counts) - 1
        joint = np.zeros(last[-1], dtype=bool)
        joint[last[:-1]] = True
        return cls(last - counts + 1, last, np.repeat(np.arange(len(counts)), counts), joint)

    def local(self) -> Tuple[np.ndarray, np.ndarray]:
        """Points (M,) from the start and to the end of their segment."""
        index = np.arange(len(self.segment))
        return index - self.first[self.segment], self.last[self.segment] - index


def arc_length(q: np.ndarray, v: np.ndarray, layout: Layout, floor: float) -> np.ndarray:
    """Joint-space arc length (M,) of points ``q`` (M, n) at segment parameters ``v`` (M,).

    Chord lengths (rad) plus ``floor v`` so that it increases strictly where nothing moves;
    each joint interval counts 1 (it is never used as a step).
    """
    ds = np.linalg.norm(np.diff(q, axis=0), axis=-1) + floor * np.diff(v)
    ds[layout.joint] = 1.0
    return np.concatenate([[0.0], np.cumsum(ds)])


def _derivative(s: np.ndarray, layout: Layout) -> Callable[[np.ndarray], np.ndarray]:
    """``d/ds`` of values (n, M) at arc lengths ``s`` (M,): three-point second-order
    differences inside each segment, one-sided at its ends (as ``np.gradient``)."""
    centre = np.arange(len(s))
    ends = np.concatenate([layout.first, layout.last])
    centre[ends] += np.repeat([1, -1], len(layout.first))
    index = centre + np.arange(-1, 2)[:, None]              # (3, M), one segment each
    x0, x1, x2 = s[index] - s                               # Lagrange nodes around 0
    weights = np.stack([-(x1 + x2) / ((x0 - x1) * (x0 - x2)),
                        -(x0 + x2) / ((x1 - x0) * (x1 - x2)),
                        -(x0 + x1) / ((x2 - x0) * (x2 - x1))])

    def derivative(f: np.ndarray) -> np.ndarray:
        d = np.empty_like(f)
        inner = weights[:, 1:-1]
        d[:, 1:-1] = inner[0] * f[:, :-2] + inner[1] * f[:, 1:-1] + inner[2] * f[:, 2:]
        d[:, ends] = np.einsum('jk,njk->nk', weights[:, ends], f[:, index[:, ends]])
        return d
    return derivative


def _ends_min(values: np.ndarray, layout: Layout) -> np.ndarray:
    """Per interval (M - 1,) the smaller of the values (M,) at its ends; 0 at joints."""
    pairs = np.minimum(values[:-1], values[1:])
    pairs[layout.joint] = 0.0
    return pairs


def _min_plus(cap: np.ndarray, up: np.ndarray, down: np.ndarray,
              ds: np.ndarray) -> np.ndarray:
    """Largest ``x <= cap`` (M,) changing by at most ``2 up ds`` (rising) and ``2 down ds``
    (falling) over the intervals (M - 1,)."""
    rise = np.concatenate([[0.0], np.cumsum(2.0 * up * ds)])
    forward = rise + np.minimum.accumulate(cap - rise)
    fall = np.concatenate([[0.0], np.cumsum(2.0 * down * ds)])
    back = fall[-1] - fall
    return back + np.minimum.accumulate((forward - back)[::-1])[::-1]


def _limits(dq: np.ndarray, ddq: np.ndarray, vmax: np.ndarray, amax: np.ndarray,
            ds: np.ndarray, layout: Layout) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cap (M,) of ``x`` and the budgets ``up``, ``down`` (M - 1,) of ``d2s/dt2``.

    ``dq``, ``ddq`` (n, M), one row per crease, are the first and second derivatives of
    the fold angles by arc length, ``vmax``, ``amax`` (n, 1) the limits.  The cap is 0 at
    rest; ``x`` never needs more than ``sum(v_max^2)`` (the tangent is a unit vector), nor
    a budget more than takes ``x`` there in one step, which keeps still segments finite.
    """
    ceiling = float(np.sum(vmax ** 2))
    most = ceiling / (2.0 * ds.min())
    steep = np.abs(dq)
    with np.errstate(divide='ignore'):
        cap = np.minimum(1.0 / np.max(steep / vmax, axis=0) ** 2,
                         CURVATURE_SHARE / np.max(np.abs(ddq) / amax, axis=0))
        cap = np.minimum(cap, ceiling)
        cap[layout.first], cap[layout.last] = 0.0, 0.0
        full = np.minimum(_ends_min(1.0 / np.max(steep / amax, axis=0), layout), most)
        cap = np.minimum(cap, _min_plus(cap, full, full, ds))
        against = np.sign(dq) * ddq * cap               # > 0: works against speeding up
        up, down = (np.minimum(_ends_min(1.0 / np.max(
            steep / (amax - np.maximum(sign * against, 0.0)), axis=0), layout), most)
            for sign in (1.0, -1.0))
    return cap, up, down


def _rest_reference(s: np.ndarray, up: np.ndarray, down: np.ndarray,
                    layout: Layout) -> np.ndarray:
    """``C s^(4/3)`` from both rest points of every segment (M,), combined harmonically.

    ``C`` makes it tangent to the ramp ``d2s/dt2 = up`` (``down`` at the end) at the
    ``JERK_POINTS``-th point: constant jerk before, as from fold angles cubic in time.
    """
    a, b, seg = layout.first, layout.last, layout.segment
    k = np.minimum(JERK_POINTS, (b - a) // 2)
    start = (1.5 * up[a] / np.cbrt(s[a + k] - s[a]))[seg] * (s - s[a][seg]) ** (4 / 3)
    stop = (1.5 * down[b - 1] / np.cbrt(s[b] - s[b - k]))[seg] * (s[b][seg] - s) ** (4 / 3)
    with np.errstate(divide='ignore'):
        return 1.0 / (1.0 / start + 1.0 / stop)


def _smooth(x: np.ndarray, reference: np.ndarray, layout: Layout) -> np.ndarray:
    """``x`` (M,) relative to ``reference``, eroded then averaged over ``2 SMOOTHING + 1``
    points of its own segment: never above ``x``, and kinks become ramps."""
    with np.errstate(divide='ignore', invalid='ignore'):
        ratio = np.minimum(x / reference, 1.0)
    ratio[layout.first], ratio[layout.last] = 1.0, 1.0
    k = SMOOTHING
    at = np.arange(len(x)) + 2 * k * (layout.segment + 1)   # segments 2 k ones apart
    padded = np.ones(at[-1] + 2 * k + 1)
    padded[at] = ratio
    width = len(padded) - 2 * k
    low = np.min([padded[j:j + width] for j in range(2 * k + 1)], axis=0)      # at j + k
    mean = np.mean([low[j:j + width - 2 * k] for j in range(2 * k + 1)], axis=0)
    smooth = reference * mean[at - 2 * k]
    smooth[layout.first], smooth[layout.last] = 0.0, 0.0
    return smooth


def _durations(s: np.ndarray, x: np.ndarray, layout: Layout) -> np.ndarray:
    """Time of every interval (M - 1,), s: constant ``d2s/dt2`` inside, ``s ~ t^3`` on the
    first and last of a segment (``x ~ s^(4/3)``), at least ``MIN_INTERVAL``; 0 at joints."""
    ds = np.diff(s)
    rate = np.sqrt(x)
    with np.errstate(divide='ignore'):
        h = 2.0 * ds / (rate[:-1] + rate[1:])
    h[layout.first] = 3.0 * ds[layout.first] / rate[layout.first + 1]
    h[layout.last - 1] = 3.0 * ds[layout.last - 1] / rate[layout.last - 1]
    h = np.maximum(h, MIN_INTERVAL)
    h[layout.joint] = 0.0
    return h


def controller_spline(h: np.ndarray, q: np.ndarray, layout: Layout
                      ) -> Tuple[np.ndarray, np.ndarray]:
    """Velocities and accelerations (M, n) at the points of the C2 cubic spline through
    positions ``q`` (M, n) with interval times ``h`` (M - 1,), at rest at every segment end.

    The first and last interval of a segment are the cubics ``tau^3`` from rest; the spline
    between is clamped to their velocities and solved for the inner velocities (one
    tridiagonal system, a block per segment).
    """
    step = np.where(layout.joint, 1.0, h)[:, None]
    slope = np.diff(q, axis=0) / step
    a, b = layout.first, layout.last
    vel = np.zeros_like(q)
    vel[a + 1], vel[b - 1] = 3.0 * slope[a], 3.0 * slope[b - 1]
    start, end = layout.local()
    free = (start >= 2) & (end >= 2)                    # unknown velocities
    before, after = h[:-1, None], h[1:, None]           # around points 1 .. M - 2
    rhs = 3.0 * (after * slope[:-1] + before * slope[1:]) - after * vel[:-2] \
        - before * vel[2:]
    bands = np.stack([before[:, 0] * free[2:], 2.0 * (before[:, 0] + after[:, 0]),
                      after[:, 0] * free[:-2]])[:, free[1:-1]]
    bands[0] = np.roll(bands[0], 1)
    bands[2] = np.roll(bands[2], -1)
    if bands.shape[1]:
        vel[free] = solve_banded((1, 1), bands, rhs[free[1:-1]])
    acc = np.zeros_like(q)
    acc[:-1] = (6.0 * slope - 4.0 * vel[:-1] - 2.0 * vel[1:]) / step   # from the next interval
    acc[b - 1] = (2.0 * vel[b - 2] + 4.0 * vel[b - 1] - 6.0 * slope[b - 2]) / h[b - 2, None]
    acc[a], acc[b] = 0.0, 0.0
    return vel, acc


def _unit_roots(p: np.ndarray, r: np.ndarray) -> Tuple[np.ndarray, np.ndarray]:
    """Real roots of ``tau^2 + p tau + r`` clipped to [0, 1]; 1 where there are none."""
    with np.errstate(invalid='ignore'):
        root = np.sqrt(0.25 * p ** 2 - r)
    roots = (-0.5 * p - root, -0.5 * p + root)
    return tuple(np.clip(np.where(np.isfinite(t), t, 1.0), 0.0, 1.0) for t in roots)


def _rest_interval_peaks(rise: np.ndarray, h: np.ndarray, end_acc: np.ndarray
                         ) -> Tuple[np.ndarray, np.ndarray]:
    """Largest |velocity| and |acceleration| (k, n) of the controller's quintics from rest
    (zero velocity and acceleration) over ``rise`` (k, n) in ``h`` (k, 1) s, arriving with
    velocity ``3 rise / h`` and acceleration ``end_acc`` (k, n); the cubics ``tau^3``
    (no accelerations given) are included."""
    e = end_acc * h ** 2 - 6.0 * rise               # the quintic minus the cubic tau^3
    with np.errstate(divide='ignore', invalid='ignore'):
        ratio = rise / e
    one = np.ones_like(e)
    acc_at = _unit_roots(-0.8 * one, 0.1 + 0.2 * ratio) + (one,)      # jerk 0, and the end
    vel_at = _unit_roots(-1.2 * one, 0.3 + 0.6 * ratio) + (one,)      # acceleration 0
    acc = np.max([np.abs(6 * rise * t + e * t * (3 - t * (12 - 10 * t))) for t in acc_at],
                 axis=0)
    vel = np.max([np.abs(t ** 2 * (3 * rise + e * (1.5 - t * (4 - 2.5 * t)))) for t in vel_at],
                 axis=0)
    return vel / h, np.maximum(acc, 6.0 * np.abs(rise)) / h ** 2


def spline_peaks(h: np.ndarray, q: np.ndarray, vel: np.ndarray, acc: np.ndarray,
                 layout: Layout) -> Tuple[np.ndarray, np.ndarray]:
    """Largest |velocity| and |acceleration| (K, n) per segment of the controller's
    polynomials through the points (quintic with accelerations, cubic without).

    ``h`` (M - 1,) are the interval times, s; ``q``, ``vel``, ``acc`` (M, n) the points'
    positions, velocities and accelerations from :func:`controller_spline`.  Inner
    intervals are the spline's cubics: acceleration extreme at the points, velocity at the
    vertex of its parabola; the rest intervals are measured by ``_rest_interval_peaks``.
    """
    rise = np.diff(q, axis=0)
    a, b = layout.first, layout.last
    t = np.where(layout.joint, 1.0, h)[:, None]
    v0, v1 = vel[:-1] * t, vel[1:] * t
    c2, c3 = 3.0 * rise - 2.0 * v0 - v1, v0 + v1 - 2.0 * rise
    with np.errstate(divide='ignore', invalid='ignore'):
        tau = np.clip(np.nan_to_num(-c2 / (3.0 * c3)), 0.0, 1.0)
    vertex = np.abs(v0 + tau * (2.0 * c2 + 3.0 * c3 * tau)) / t
    vertex[a], vertex[b - 1], vertex[layout.joint] = 0.0, 0.0, 0.0
    ends = _rest_interval_peaks(np.concatenate([rise[a], -rise[b - 1]]),
                                np.concatenate([h[a], h[b - 1]])[:, None],
                                np.concatenate([acc[a + 1], acc[b - 1]]))
    k = len(a)
    peak_vel = np.maximum.reduce([np.maximum.reduceat(np.abs(vel), a), ends[0][:k],
                                  ends[0][k:], np.maximum.reduceat(vertex, a)])
    peak_acc = np.maximum.reduce([np.maximum.reduceat(np.abs(acc), a), ends[1][:k],
                                  ends[1][k:]])
    return peak_vel, peak_acc


def rest_to_rest(q: np.ndarray, v: np.ndarray, counts: np.ndarray, vmax: np.ndarray,
                 amax: np.ndarray, floor: float) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Times, velocities and accelerations of consecutive segments, each from rest to rest.

    Parameters
    ----------
    q : ndarray, shape (M, n)
        Fold angles of the points of all segments, concatenated, rad; a waypoint is the
        last point of one segment and again the first of the next.
    v : ndarray, shape (M,)
        Segment parameter of every point, increasing inside each segment.
    counts : ndarray of int, shape (K,)
        Points per segment, each at least 5.
    vmax, amax : ndarray, shape (n,)
        Per-crease limits, rad/s and rad/s^2.
    floor : float
        Arc length counted per unit of ``v`` on top of the motion, rad.

    Returns
    -------
    times : ndarray, shape (M,)
        Seconds from the first point; a waypoint has the same time twice.
    velocities, accelerations : ndarray, shape (M, n)
        rad/s, rad/s^2; zero at every segment end.
    """
    layout = Layout.of(counts)
    s = arc_length(q, v, layout, floor)
    ds = np.diff(s)
    derivative = _derivative(s, layout)
    dq = derivative(np.ascontiguousarray(q.T))
    cap, up, down = _limits(dq, derivative(dq), vmax[:, None], amax[:, None], ds, layout)
    reference = _rest_reference(s, up, down, layout)
    x = _smooth(_min_plus(np.minimum(cap, reference), up, down, ds), reference, layout)
    h = _durations(s, x, layout)
    vel, acc = controller_spline(h, q, layout)
    peak_vel, peak_acc = spline_peaks(h, q, vel, acc, layout)
    slower = np.maximum(1.0, np.maximum(np.max(peak_vel / vmax, axis=-1),
                                        np.sqrt(np.max(peak_acc / amax, axis=-1))))
    h = h * slower[layout.segment[:-1]]
    point = slower[layout.segment, None]
    return np.concatenate([[0.0], np.cumsum(h)]), vel / point, acc / point ** 2
