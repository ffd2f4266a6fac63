"""Closed-form collision probabilities the chapter 8 study is compared with.

(8.42)-(8.43): a 2-D Brownian obstacle of intensity sigma_o moves sigma_o sqrt(DT) sqrt(pi/2)
(the Rayleigh mean) in a sample time DT, so its expected speed relative to the UAV's v is
alpha = sigma_o sqrt(pi) / (v sqrt(2 DT)).

(8.44): with N obstacles in an area A, "the UAV moving as another circular obstacle without
control", the expected collision probability is N pi ((R_min + d) + v12 DT)^2 / A, with v12 the
relative speed; the text's v12 = 0.17 m/s is v + alpha v (the head-on sum of the two speeds).
What it measures: the expected fraction of the area within (R_min + d) + v12 DT of some obstacle,
i.e. the chance that a uniformly placed UAV is within reach of an obstacle over ONE sample
interval DT (first order in N: a sum of disc areas, overlaps not removed). It has no flight
length in it, so it is a per-interval rate, not a per-run probability.

A per-run reference with a known answer (static obstacles): N obstacles of radius d placed
uniformly at density lambda = N / A and a UAV flying a straight line of length L collide with
none with probability exp(-lambda (2 d L + pi d^2)) (the stadium the disc sweeps; away from the
borders); exp(-lambda 2 d L) when no obstacle may overlap the start.
"""

from __future__ import annotations

import math

TEXT_V12 = 0.17
"""The relative speed (m/s) section 8.7 prints for (8.44)."""


def speed_ratio(sigma_o: float, v: float, dt: float) -> float:
    """alpha of (8.43): the Brownian obstacle's expected speed over DT relative to v."""
    return sigma_o * math.sqrt(math.pi) / (v * math.sqrt(2.0 * dt))


def relative_speed(sigma_o: float, v: float, dt: float) -> float:
    """v12 = v + alpha v (m/s): the text's 0.17 m/s for sigma_o = 0.038, v = 0.1, DT = 0.5."""
    return v * (1.0 + speed_ratio(sigma_o, v, dt))


def collision_8_44(n: int, area: float, r_min: float, d: float, v12: float, dt: float) -> float:
    """(8.44): N pi ((R_min + d) + v12 DT)^2 / A, the per-interval no-control collision chance."""
    return n * math.pi * ((r_min + d) + v12 * dt) ** 2 / area


def no_collision_straight(density: float, d: float, length: float, clear_start: bool = False) -> float:
    """P(no collision) of a straight flight of ``length`` among static discs of radius ``d`` at
    ``density`` (1/m^2): exp(-lambda (2 d L + pi d^2)), or exp(-lambda 2 d L) given a clear start."""
    swept = 2.0 * d * length + (0.0 if clear_start else math.pi * d * d)
    return math.exp(-density * swept)
