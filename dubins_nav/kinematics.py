"""Kinematics of the simulated agents (docs/model.md#simulation-kinematics).

World frame: x, y in the tables' length unit, heading theta in radians from the x axis. A
controlled Dubins vehicle holds its turn rate u over a sample time and moves along the exact arc;
stochastic headings, Brownian obstacles and wind use Euler-Maruyama increments with sqrt(dt) noise.
"""

from __future__ import annotations

import numpy as np

from .angles import TWO_PI, wrap  # noqa: F401  (the one angle wrap; re-exported)


def arc_step(x, y, theta, v, u, dt: float):
    """Exact Dubins motion (x' = v cos theta, y' = v sin theta, theta' = u) for a turn rate ``u``
    held over ``dt`` seconds; arrays broadcast. Returns (x, y, theta), theta wrapped."""
    x, y, theta, v, u = (np.asarray(a, dtype=float) for a in (x, y, theta, v, u))
    du = u * dt
    straight = np.abs(du) < 1e-9
    # chord form: sin and cos of the half-angle keep the straight limit exact
    half = 0.5 * du
    length = np.where(straight, v * dt, v * dt * np.sinc(half / np.pi))
    mid = theta + half
    return x + length * np.cos(mid), y + length * np.sin(mid), wrap(theta + du)


def heading_noise(theta, sigma, dt: float, rng: np.random.Generator):
    """Euler-Maruyama step of a random-walk heading d theta = sigma dW (sigma in rad/sqrt(s))."""
    theta = np.asarray(theta, dtype=float)
    return wrap(theta + np.asarray(sigma) * np.sqrt(dt) * rng.standard_normal(theta.shape))


def brownian_step(x, y, sigma, dt: float, rng: np.random.Generator):
    """Euler-Maruyama step of planar Brownian motion with intensity sigma per axis (length/sqrt(s))."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    s = np.asarray(sigma) * np.sqrt(dt)
    return x + s * rng.standard_normal(x.shape), y + s * rng.standard_normal(y.shape)


def relative_state(own, other) -> np.ndarray:
    """(r, phi, alpha) of ``other`` seen from ``own`` (both (..., 3) arrays of x, y, theta):
    distance, bearing to the other relative to own heading, other's heading minus own, the angles
    in [-pi, pi). Shape (..., 3)."""
    own, other = np.asarray(own, dtype=float), np.asarray(other, dtype=float)
    dx, dy = other[..., 0] - own[..., 0], other[..., 1] - own[..., 1]
    r = np.hypot(dx, dy)
    phi = wrap(np.arctan2(dy, dx) - own[..., 2])
    alpha = wrap(other[..., 2] - own[..., 2])
    return np.stack([r, phi, alpha], axis=-1)


def place(own, r, phi, alpha) -> np.ndarray:
    """The pose (x, y, theta) of an agent at relative state (r, phi, alpha) from ``own``
    (the inverse of ``relative_state``). Shape (..., 3)."""
    own = np.asarray(own, dtype=float)
    bearing = own[..., 2] + phi
    return np.stack([own[..., 0] + r * np.cos(bearing), own[..., 1] + r * np.sin(bearing),
                     wrap(own[..., 2] + alpha)], axis=-1)
