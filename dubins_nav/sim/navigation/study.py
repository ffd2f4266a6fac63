"""A study's statistics (collision rates per obstacle count and controller, Figs. 11.6-11.8) and
its plots."""

from __future__ import annotations

import math

from .loop import OUTCOMES


def study_rows(rows: list[dict]) -> list[dict]:
    """Per (N, controller): runs, outcome counts, collision rate with its 95% Wilson interval,
    failed decisions per decision; sorted by controller then N."""
    from ..stats import wilson

    ctrls = [k[len("outcome_"):] for k in rows[0] if k.startswith("outcome_")] if rows else []
    out = []
    for c in ctrls:
        for N in sorted({int(r["obstacles"]) for r in rows}):
            sel = [r for r in rows if int(r["obstacles"]) == N]
            k = sum(r[f"outcome_{c}"] == "collided" for r in sel)
            lo, hi = wilson(k, len(sel))
            steps = sum(int(r[f"steps_{c}"]) for r in sel)
            fails = sum(int(r[f"failures_{c}"]) for r in sel)
            out.append({"controller": c, "N": N, "runs": len(sel), "collided": k,
                        "reached": sum(r[f"outcome_{c}"] == "reached" for r in sel),
                        "timeout": sum(r[f"outcome_{c}"] == "timeout" for r in sel),
                        "p_collided": k / len(sel), "lo": lo, "hi": hi,
                        "failed_decisions": fails, "decisions": steps,
                        "failure_rate": fails / steps if steps else math.nan,
                        "helped_decisions": sum(int(r.get(f"help_steps_{c}", 0)) for r in sel),
                        "runs_with_failure": sum(int(r[f"failures_{c}"]) > 0 for r in sel)})
    return out


def extra_stats(rows: list[dict]) -> list[dict]:
    """Each controller's collision rate (Wilson) and its failed-decision rate, for the aggregate table."""
    from ..stats import wilson

    out = []
    n = len(rows)
    for c in [k[len("outcome_"):] for k in rows[0] if k.startswith("outcome_")] if rows else []:
        k = sum(r[f"outcome_{c}"] == "collided" for r in rows)
        lo, hi = wilson(k, n)
        out.append({"metric": f"{c} P(collided)", "value": k / n, "lo": lo, "hi": hi, "n": k})
        steps = sum(int(r[f"steps_{c}"]) for r in rows)
        fails = sum(int(r[f"failures_{c}"]) for r in rows)
        out.append({"metric": f"{c} failed decisions (ask for help) per decision",
                    "value": fails / steps if steps else math.nan, "lo": math.nan, "hi": math.nan, "n": fails})
    return out


def plot_many(rows: list[dict], outdir):
    """study.png (collision % against N per controller with 95% intervals, Figs. 11.6-11.8) and
    study.csv, plus the outcome histogram."""
    from ...plots.navigation import study_plot
    from ...plots.runs import outcome_histogram
    from ..run_folder import write_rows

    table = study_rows(rows)
    write_rows(outdir / "study.csv", table)
    return [outdir / "study.csv", *study_plot(table, outdir / "study.png", rows[0].get("sigma_o") if rows else None),
            *outcome_histogram(rows, OUTCOMES, outdir / "outcomes.png")]
