"""Closed-form time-optimal Dubins paths to a point with free terminal heading (section 5.3).

The vehicle sits at the origin heading +x with speed ``v`` and turn rates in [-u_max, u_max]
(rho = v / u_max, the minimum turning radius); the target is at distance ``r`` and bearing
``phi`` (radians, relative to the heading, positive to the left). The synthesis (5.15)-(5.20):

- outside the turning circle on the target's side (r > 2 rho sin|phi|): turn towards the target
  until it is dead ahead, then go straight (a CS path);
- inside it (r <= 2 rho sin|phi|, sets C_-, C_+): turn away until the target lies on the circle of
  the opposite turn, then follow that circle to it (a CC path).

By mirror symmetry every function here works with ``|phi|`` (target on the left). Lengths are in
the units of ``r``; times are lengths / v (s).
"""

from __future__ import annotations

import math

import numpy as np

from ..angles import TWO_PI, wrap


def inside_turning_circle(r, phi, rho):
    """True where the target lies inside the circle of the turn towards it: r < 2 rho sin|phi|
    (the sets C_- (5.16) and C_+ (5.18)); phi = 0 is never inside (the set S_0 (5.20)).

    (5.16) and (5.18) print ``<=``: the circle itself is the switching curve, on which the
    vehicle follows the circle to the waypoint (the arrows of Fig. 5.2) with the S_+ / S_-
    control; turning away from a point on it would take the long CC path. So the curve belongs
    to S_+ and S_- here (a set of measure zero)."""
    a = np.abs(wrap(phi))
    return (np.asarray(r) < 2.0 * rho * np.sin(a)) & (a > 0)


def feedback(r, phi, u_max: float, v: float):
    """The time-optimal feedback (5.15): -u_max on S_- and C_-, 0 on S_0, +u_max on S_+ and C_+
    (rad/s), same shape as ``r`` and ``phi`` broadcast."""
    rho = v / u_max
    p = wrap(phi)
    side = np.sign(p)  # +1: target on the left
    inside = inside_turning_circle(r, p, rho)
    # outside: turn towards the target (S_+: +u_max, S_-: -u_max); inside: away (C_-, C_+);
    # phi = -pi is in S_- ((5.19): sin(pi) = 0 < r)
    u = np.where(inside, -side, side) * u_max
    u = np.where(p == -math.pi, -u_max, u)
    return np.where(p == 0, 0.0, u)


def _cs(x, y, rho):
    """CS path to (x, y >= 0) outside the left circle: (arc angle alpha, straight length)."""
    px, py = x, y - rho  # target relative to the left circle's centre (0, rho)
    m = math.hypot(px, py)
    alpha = math.atan2(py, px) + math.asin(min(1.0, rho / m))
    if alpha < -1e-12:
        alpha += TWO_PI
    return max(alpha, 0.0), math.sqrt(max(m * m - rho * rho, 0.0))


def _cc(x, y, rho):
    """CC path to (x, y >= 0) inside the left circle: right arc a, then left arc b (radians).

    After the right arc a the left circle's centre is c2 = (2 rho sin a, 2 rho cos a - rho);
    |T - c2| = rho gives D cos(a - gamma) = K with D the distance from T to the right circle's
    centre (0, -rho), gamma = atan2(x, y + rho), K = (D^2 + 3 rho^2) / (4 rho); the first root
    is a = gamma + acos(K / D)."""
    yy = y + rho
    D = math.hypot(x, yy)
    K = (D * D + 3.0 * rho * rho) / (4.0 * rho)
    a = math.atan2(x, yy) + math.acos(max(-1.0, min(1.0, K / D)))
    c2x, c2y = 2.0 * rho * math.sin(a), 2.0 * rho * math.cos(a) - rho
    b = (math.atan2(y - c2y, x - c2x) - (-a - math.pi / 2)) % TWO_PI
    return a, b, (c2x, c2y)


def path_length(r: float, phi: float, rho: float) -> float:
    """Length of the time-optimal path to the point (r, phi) with free terminal heading."""
    a = abs(float(wrap(phi)))
    x, y = r * math.cos(a), r * math.sin(a)
    if r <= 0:
        return 0.0
    if not inside_turning_circle(r, a, rho):
        alpha, s = _cs(x, y, rho)
        return rho * alpha + s
    ra, rb, _ = _cc(x, y, rho)
    return rho * (ra + rb)


def min_time(r, phi, v: float, u_max: float) -> np.ndarray:
    """Minimum time (s) to reach the point (r, phi), elementwise over broadcast arrays."""
    rho = v / u_max
    r, phi = np.broadcast_arrays(np.asarray(r, float), np.asarray(phi, float))
    out = np.array([path_length(ri, pi, rho) for ri, pi in zip(r.ravel(), phi.ravel())])
    return out.reshape(r.shape) / v


def _arc_entry(c, rho, start, sense, sweep, target, R):
    """First turn angle in [0, sweep] at which the arc c + rho (cos psi, sin psi), psi = start +
    sense * theta, comes within R of target; None if it does not. Distance^2 = m^2 + rho^2 +
    2 rho m cos(psi - omega) with (m, omega) the polar form of c - target."""
    wx, wy = c[0] - target[0], c[1] - target[1]
    m = math.hypot(wx, wy)
    if m == 0:
        return 0.0 if rho <= R else None
    kappa = (R * R - m * m - rho * rho) / (2.0 * rho * m)
    if kappa >= 1:
        return 0.0
    if kappa < -1:
        return None
    A = math.acos(kappa)  # inside where (psi - omega) mod 2 pi is in [A, 2 pi - A]
    d0 = (sense * (start - math.atan2(wy, wx))) % TWO_PI
    if A <= d0 <= TWO_PI - A:
        theta = 0.0
    elif d0 < A:
        theta = A - d0
    else:
        theta = TWO_PI - d0 + A
    return theta if theta <= sweep + 1e-12 else None


def _line_entry(p, e, length, target, R):
    """First distance t in [0, length] along p + t e within R of target; None if none."""
    qx, qy = p[0] - target[0], p[1] - target[1]
    q = qx * e[0] + qy * e[1]
    c = qx * qx + qy * qy - R * R
    if c <= 0:
        return 0.0
    disc = q * q - c
    if disc < 0:
        return None
    t = -q - math.sqrt(disc)
    return t if 0 <= t <= length + 1e-12 else None


def entry_length(r: float, phi: float, rho: float, R: float) -> float:
    """Length along the time-optimal path to (r, phi) until the distance to the target first
    drops to R (the dissertation's stopping rule r_w <= R_min); 0 if r <= R already."""
    if r <= R:
        return 0.0
    a = abs(float(wrap(phi)))
    T = (r * math.cos(a), r * math.sin(a))
    if not inside_turning_circle(r, a, rho):
        alpha, s = _cs(T[0], T[1], rho)
        th = _arc_entry((0.0, rho), rho, -math.pi / 2, +1, alpha, T, R)
        if th is not None:
            return rho * th
        p = (rho * math.sin(alpha), rho - rho * math.cos(alpha))
        t = _line_entry(p, (math.cos(alpha), math.sin(alpha)), s, T, R)
        return rho * alpha + (t if t is not None else s)
    ra, rb, c2 = _cc(T[0], T[1], rho)
    th = _arc_entry((0.0, -rho), rho, math.pi / 2, -1, ra, T, R)
    if th is not None:
        return rho * th
    th = _arc_entry(c2, rho, -ra - math.pi / 2, +1, rb, T, R)
    return rho * (ra + (th if th is not None else rb))


def entry_time(r, phi, v: float, u_max: float, R: float) -> np.ndarray:
    """Time (s) along the optimal path to the point until within R of it, elementwise."""
    rho = v / u_max
    r, phi = np.broadcast_arrays(np.asarray(r, float), np.asarray(phi, float))
    out = np.array([entry_length(ri, pi, rho, R) for ri, pi in zip(r.ravel(), phi.ravel())])
    return out.reshape(r.shape) / v


def simulate_feedback(r, phi, v: float, u_max: float, R: float, dt: float, max_time: float):
    """Sampled-data simulation of the feedback (5.15) from every (r, phi) until r_w <= R.

    The vehicle starts at the origin heading +x, the waypoint at r (cos phi, sin phi). Each step
    holds the control over ``dt`` and integrates the arc exactly (5.1)-(5.3); on S_+ and S_-
    the turn rate is capped at |phi|/dt so the vehicle lands on S_0 (phi = 0) instead of
    chattering across it. Returns (time (s), reached (bool)), shapes of the broadcast input;
    the time is that of the first sample at which r_w <= R (so at most ``dt`` late).
    """
    r, phi = np.broadcast_arrays(np.asarray(r, float), np.asarray(phi, float))
    tx, ty = r * np.cos(phi), r * np.sin(phi)
    x, y, th = np.zeros(r.shape), np.zeros(r.shape), np.zeros(r.shape)
    t = np.zeros(r.shape)
    done = r <= R
    rho = v / u_max
    for _ in range(int(math.ceil(max_time / dt))):
        if done.all():
            break
        dx, dy = tx - x, ty - y
        rw = np.hypot(dx, dy)
        pw = wrap(np.arctan2(dy, dx) - th)  # (5.13)-(5.14)
        u = feedback(rw, pw, u_max, v)
        outside = ~inside_turning_circle(rw, pw, rho)
        u = np.where(outside, np.sign(u) * np.minimum(np.abs(u), np.abs(pw) / dt), u)
        turn = u * dt
        safe = np.where(u == 0, 1.0, u)
        nx = np.where(u == 0, x + v * dt * np.cos(th), x + v / safe * (np.sin(th + turn) - np.sin(th)))
        ny = np.where(u == 0, y + v * dt * np.sin(th), y - v / safe * (np.cos(th + turn) - np.cos(th)))
        live = ~done
        x, y, th = np.where(live, nx, x), np.where(live, ny, y), np.where(live, th + turn, th)
        t = np.where(live, t + dt, t)
        done = done | (np.hypot(tx - x, ty - y) <= R)
    return t, done
