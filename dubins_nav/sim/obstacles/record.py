"""A single run's record: the series columns of each decision, and the run's plots."""

from __future__ import annotations

import numpy as np

from ..engine import RunResult


def decision_columns(d, u: np.ndarray, close: np.ndarray) -> dict:
    """The series' controller columns of one composed decision ``d`` (a ``loop.Step``): the
    waypoint's (r, phi) and value V_w, the obstacles' summed and largest V_o, how many are in
    the table's range (``close``: their distances), whether it fell back, and the composite cost
    of every candidate turn rate ``u`` (rad/s)."""
    wt, ot, dec = d.waypoint, d.obstacles, d.decision
    extra = {"r_w": float(d.rw), "phi_w": float(d.pw), "V_w": float(wt.value[0]),
             "V_o_sum": float(ot.value.sum()) if ot is not None else 0.0,
             "V_o_max": float(ot.value.max()) if ot is not None else 0.0,
             "in_range": int(len(close)), "fallback": int(dec.fallback)}
    for kk, uk in enumerate(u):
        extra[f"cost[{uk:g}]"] = float(dec.cost[kk])
    return extra


def plot_run(result: RunResult, outdir):
    """Trajectory snapshots (Figs. 5.5, 5.6, 8.4 style), values and controls over time."""
    from ...plots.obstacles import obstacle_run

    return obstacle_run(outdir / "series.csv", result.meta, outdir)
