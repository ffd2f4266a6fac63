"""A single run's record: the series row of each UAV at each sample time, and the run's plots."""

from __future__ import annotations

import numpy as np

from ..engine import RunResult, Series

MODES = {"orbit": 0, "avoid": 1, "escape": 2}  # the series' ``mode`` column: which rule chose u


def add_uav(series: Series, t: float, name: str, X: np.ndarray, dec, in_shadow: bool, r_T: float, phi_T: float,
            obs: np.ndarray) -> None:
    """The row of UAV ``name`` at time t (s): pose X, its decision ``dec`` (turn rate, the rule
    that chose it, V_max), whether it is in a shadow, its (r_T, phi_T) to the target and its
    distance to the nearest of the shadow obstacles ``obs`` (K, 2)."""
    r_o = np.hypot(obs[:, 0] - X[0], obs[:, 1] - X[1]) if len(obs) else np.array([np.inf])
    add_uav_row(series, t, name, X, dec.u, MODES[dec.mode], dec.V_max, in_shadow, r_T, phi_T, float(r_o.min()))


def add_uav_row(series: Series, t: float, name: str, X, u: float, mode: int, V_max: float, in_shadow: bool,
                r_T: float, phi_T: float, nearest: float) -> None:
    """The row of UAV ``name`` at time t (s): pose X (x, y m, heading rad), turn rate u (rad/s),
    the rule that chose it (``MODES``), max_i V (nan when no obstacle decided), whether it is in
    a shadow, its (r_T m, phi_T rad) to the target and the nearest shadow obstacle's distance (m,
    inf: none)."""
    series.add(t, name, X, u, in_shadow=int(in_shadow), r_T=float(r_T), phi_T=float(phi_T),
               nearest_obstacle=float(nearest), mode=int(mode), V_max=V_max)


def plot_run(result: RunResult, outdir):
    """Snapshots (Figs. 10.5, 10.6) and the shadows at two target positions (Fig. 10.4)."""
    from ...plots.urban import urban_run

    return urban_run(outdir / "series.csv", result.meta, outdir)
