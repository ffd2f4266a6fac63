"""The stopping rule every solve uses: the error left after a geometrically converging
iteration, estimated from its changes (max |dV| per sweep) and their observed contraction rate.
A stopping test on the last change alone is not an error bound: a slowly contracting iteration
(rate rho near 1) has rho / (1 - rho) times its last change still to come."""

from __future__ import annotations

import math


def contraction(history: list[float], lag: int = 1, window: int = 3, rho_min: float = 0.0) -> float:
    """The largest contraction per step over the last ``window`` steps ``lag`` apart of the
    changes ``history``, at least ``rho_min``; nan while unknown (too few steps, or not finite)."""
    if len(history) < lag * window + 1:
        return math.nan
    rho = rho_min
    for k in range(window):
        a, b = history[-1 - k * lag], history[-1 - (k + 1) * lag]
        if not (b > 0 and math.isfinite(a) and math.isfinite(b)):
            return math.nan
        rho = max(rho, (a / b) ** (1.0 / lag))
    return rho


def error_estimate(history: list[float], lag: int = 1, window: int = 3, safety: float = 2.0,
                   rho_min: float = 0.0, floor: float = 0.0, rho_before: float = math.nan) -> float:
    """The error left after the last step of a geometrically converging iteration whose changes
    were ``history``: ``safety`` x the sum of the changes still to come, inf until the rate is
    known and below 1.

    A cycle of ``lag`` steps (a forward and a backward sweep) contracts by p = rho^lag, rho the
    ``contraction``; inside a cycle the steps need not do equal work, so the change i steps ahead
    is bounded by the largest ratio over the window of a change i steps after one of the same
    place in the cycle, and at least rho^i (``_ahead``): the sum is
    delta (a_1 + ... + a_{lag-1} + p) / (1 - p), which is delta rho / (1 - rho) when every step
    contracts alike. (Measured on a 41 x 36 obstacle hazard table: forward sweeps cut the error
    tenfold and backward ones 2.3-fold, and after a backward sweep the error was 0.75 of its
    change, where rho / (1 - rho) read 0.27.)

    The observed ratio creeps up as fast error modes die, so the latest one underestimates the
    rate of what is left. The safety factor covers that (measured: the plain estimate was 3x
    below the actual error on a small inspection solve; tests/test_engine_methods.py), and while
    the ratio still rises over the window, p is raised by that rise (``_rise``): after BiCGSTAB
    on chapter 7's red time table at 30 x 24 x 24 the pairs' ratios rose 0.78, 0.79, 0.81, 0.84
    over the 16 plain sweeps, the slow mode's being ~0.986, and the estimate was 2.2e-7 against
    an error of 2.5e-7.

    After an extrapolation jump the fast modes left decay quickly and hide what remains of the
    slow one: ``rho_min``, the slow mode's rate measured before the jump, bounds rho from below.
    Once the change is at the rounding ``floor`` the ratios are noise: ``rho_before``, the last
    rate measured above it, stands in, for every step alike."""
    if not history:
        return math.inf
    delta = history[-1]
    if delta == 0.0:
        return 0.0
    rho = contraction(history, lag, window, rho_min)
    read = rho < 1.0 and delta > floor
    if not rho < 1.0 and delta <= floor and rho_before < 1.0:
        rho = max(rho_before, rho_min)
    if not rho < 1.0:
        return math.inf
    p = rho ** lag
    if read:
        p += _rise(history, lag, window)
        if not p < 1.0:
            return math.inf
        rho = p ** (1.0 / lag)
    ahead = sum(max(rho ** i, _ahead(history, lag, window, i) if read else 0.0) for i in range(1, lag))
    return safety * delta * (ahead + p) / (1.0 - p)


def _rise(history: list[float], lag: int, window: int) -> float:
    """How much a cycle's contraction rose over the window: the latest cycle's ratio less the
    oldest's, or 0. A rate still rising is that of modes still dying; the next window's is
    assumed to rise as much again."""
    n = len(history) - 1
    latest = history[n] / history[n - lag]
    oldest = history[n - lag * (window - 1)] / history[n - lag * window]
    return max(0.0, latest - oldest)


def _ahead(history: list[float], lag: int, window: int, i: int) -> float:
    """The largest ratio of a change ``i`` steps after another at the last step's place in a cycle
    of ``lag`` steps, over the last ``window`` cycles (``history`` long enough: ``contraction``)."""
    n = len(history) - 1
    return max(history[n - lag * j + i] / history[n - lag * j] for j in range(1, window + 1))
