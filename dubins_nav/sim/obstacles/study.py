"""A study's statistics beyond the outcome rates: the no-control reference's rates, (8.44), the
static straight-line prediction, the runs that left the area, fallback decisions; and its plots."""

from __future__ import annotations

import math

import numpy as np

from .loop import OUTCOMES


def extra_stats(rows: list[dict]) -> list[dict]:
    """The reference's outcome rates (Wilson), its per-interval collision rate, (8.44) and the
    static straight-line prediction, for the aggregate table."""
    from ..stats import wilson

    out = []
    n = len(rows)
    if n and "reference_outcome" in rows[0]:
        for name in OUTCOMES:
            k = sum(r["reference_outcome"] == name for r in rows)
            lo, hi = wilson(k, n)
            out.append({"metric": f"reference P({name})", "value": k / n, "lo": lo, "hi": hi, "n": k})
        k = sum(r["reference_outcome"] == "collided" for r in rows)
        steps = sum(r["reference_steps"] for r in rows)
        lo, hi = wilson(k, steps)
        out.append({"metric": "reference collisions per interval", "value": k / steps if steps else math.nan,
                    "lo": lo, "hi": hi, "n": steps})
        if "reference_p_static" in rows[0]:
            out.append({"metric": "reference P(collided) static straight-line theory",
                        "value": float(np.mean([r["reference_p_static"] for r in rows])), "lo": math.nan,
                        "hi": math.nan, "n": n})
    if n and rows[0].get("left_area") is not None:
        k = sum(int(r["left_area"]) for r in rows)
        lo, hi = wilson(k, n)
        out.append({"metric": "P(UAV left the area)", "value": k / n, "lo": lo, "hi": hi, "n": k})
    if n and "p_8_44" in rows[0]:
        out.append({"metric": "(8.44) per interval", "value": rows[0]["p_8_44"], "lo": math.nan,
                    "hi": math.nan, "n": n})
    if n:
        k = sum(r["steps"] for r in rows)
        f = sum(r["fallbacks"] for r in rows)
        out.append({"metric": "fallback decisions (no control met (8.39))", "value": f / k if k else math.nan,
                    "lo": math.nan, "hi": math.nan, "n": f})
    return out


def plot_many(rows: list[dict], outdir):
    """Outcome rates and end times, with the reference's."""
    from ...plots.runs import outcome_histogram

    return outcome_histogram(rows, OUTCOMES, outdir / "outcomes.png")
