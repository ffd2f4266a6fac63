"""A single run's record: the series rows of every sample time (blues with their assignment and
expected times, reds), and the run's plots."""

from __future__ import annotations

import math

from ...control.assignment import assignment_cost
from ..engine import RunResult


def assignment_label(pairs, cols, blue_names, red_names) -> str:
    return " ".join(f"{blue_names[j]}>{red_names[cols[i]]}" for j, i in pairs)


def record_step(series, mode, t, B, u, R, alive, current, cols, T, target, blue_names, red_names) -> None:
    """Series rows of one sample time: every blue (its red, expected times, the assignment's cost
    C_k(t) and C_k(tau^s)) and every red (inspected or not)."""
    if series is None:
        return
    cost_now = assignment_cost(T, current.pairs) if current is not None else math.nan
    label = assignment_label(current.pairs, cols, blue_names, red_names) if current is not None else ""
    col_of = {int(c): k for k, c in enumerate(cols)}
    for j, name in enumerate(blue_names):
        extra = {"mode": mode, "target": red_names[target[j]] if target is not None else "",
                 "T": float(T[j, col_of[int(target[j])]]) if target is not None else math.nan,
                 "cost": cost_now, "cost_at_switch": current.cost if current is not None else math.nan,
                 "assignment": label}
        for i, rn in enumerate(red_names):
            extra[f"T[{rn}]"] = float(T[j, col_of[i]]) if (T is not None and i in col_of) else math.nan
        series.add(t, name, B[j], u[j], **extra)
    for i, name in enumerate(red_names):
        series.add(t, name, R[i], 0.0, mode=mode, inspected=int(not alive[i]))


def plot_run(result: RunResult, outdir):
    """Per mode: Fig. 9.7-style trajectory snapshots and Fig. 9.8-style cost and assignment over time."""
    from ...plots.inspection import team_run

    return team_run(outdir / "series.csv", result.meta, outdir)
