"""A study's statistics (percent of time in shadow per N_B and controller, Fig. 10.7) and its plots."""

from __future__ import annotations

import math

import numpy as np

from .schema import CONTROLLERS


def study_rows(rows: list[dict]) -> list[dict]:
    """Per N_B and controller: the percent of time in shadow, mean, standard deviation (the
    band of Fig. 10.7) and the 95% interval of the mean; and the paired difference orbit - avoid."""
    from ..stats import mean_interval

    out = []
    counts = sorted({r["buildings"] for r in rows})
    ctrls = [c for c in CONTROLLERS if f"shadow_pct_{c}" in rows[0]] if rows else []
    for n_b in counts:
        sel = [r for r in rows if r["buildings"] == n_b]
        for c in ctrls:
            x = np.array([r[f"shadow_pct_{c}"] for r in sel])
            m, lo, hi = mean_interval(x)
            out.append({"buildings": n_b, "controller": c, "runs": len(x), "mean_pct": m,
                        "std_pct": float(x.std(ddof=1)) if len(x) > 1 else math.nan, "ci95_lo": lo, "ci95_hi": hi})
        if len(ctrls) == 2:
            diff = np.array([r["shadow_pct_orbit"] - r["shadow_pct_avoid"] for r in sel])
            m, lo, hi = mean_interval(diff)
            out.append({"buildings": n_b, "controller": "orbit - avoid (paired)", "runs": len(diff), "mean_pct": m,
                        "std_pct": float(diff.std(ddof=1)) if len(diff) > 1 else math.nan, "ci95_lo": lo,
                        "ci95_hi": hi})
    return out


def extra_stats(rows: list[dict]) -> list[dict]:
    """The study's numbers for the aggregate table: mean percent in shadow per N_B and controller."""
    return [{"metric": f"% in shadow, N_B = {r['buildings']}, {r['controller']}", "value": r["mean_pct"],
             "lo": r["ci95_lo"], "hi": r["ci95_hi"], "n": r["runs"]} for r in study_rows(rows)]


def plot_many(rows: list[dict], outdir):
    """Fig. 10.7: percent of time in shadow against N_B, both controllers, with the CSV."""
    from ...plots.urban import study_plot

    return study_plot(study_rows(rows), outdir / "study.png", outdir / "study.csv")
