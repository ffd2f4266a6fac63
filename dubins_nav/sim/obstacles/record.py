"""A single run's record: the series columns of each decision, and the run's plots."""

from __future__ import annotations

import numpy as np

from ..engine import RunResult


def decision_columns(d, u: np.ndarray, close: np.ndarray) -> dict:
    """The series' controller columns of one composed decision ``d`` (a ``loop.Step``, the
    reference loop's): ``columns`` of its numbers (``close``: the distances of the obstacles in
    the table's range)."""
    wt, ot, dec = d.waypoint, d.obstacles, d.decision
    return columns(d.rw, d.pw, wt.value[0], ot.value.sum() if ot is not None else 0.0,
                   ot.value.max() if ot is not None else 0.0, len(close), dec.fallback, u, dec.cost)


def columns(r_w: float, phi_w: float, v_w: float, v_o_sum: float, v_o_max: float, in_range: int,
            fallback: bool, u: np.ndarray, cost: np.ndarray) -> dict:
    """The series' controller columns of one decision: the waypoint's (r, phi) (m, rad) and value
    V_w, the obstacles' summed and largest V_o, how many are in the table's range, whether it fell
    back, and the composite cost ``cost`` (U,) of every candidate turn rate ``u`` (U,) (rad/s)."""
    extra = {"r_w": float(r_w), "phi_w": float(phi_w), "V_w": float(v_w), "V_o_sum": float(v_o_sum),
             "V_o_max": float(v_o_max), "in_range": int(in_range), "fallback": int(fallback)}
    for kk, uk in enumerate(u):
        extra[f"cost[{uk:g}]"] = float(cost[kk])
    return extra


def plot_run(result: RunResult, outdir):
    """Trajectory snapshots (Figs. 5.5, 5.6, 8.4 style), values and controls over time."""
    from ...plots.obstacles import obstacle_run

    return obstacle_run(outdir / "series.csv", result.meta, outdir)
