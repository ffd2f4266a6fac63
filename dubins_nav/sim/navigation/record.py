"""A single run's plots (its series rows are written by ``loop.fly``)."""

from __future__ import annotations

from ..engine import RunResult


def plot_run(result: RunResult, outdir):
    """snapshots.png (four panels like Figs. 11.3-11.5) and search.png (V_upper, depth, failures)."""
    from ...plots.navigation import navigation_run

    return navigation_run(outdir / "series.csv", result.meta, outdir)
