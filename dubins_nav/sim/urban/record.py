"""A single run's plots (its series rows are written by ``loop.fly``)."""

from __future__ import annotations

from ..engine import RunResult


def plot_run(result: RunResult, outdir):
    """Snapshots (Figs. 10.5, 10.6) and the shadows at two target positions (Fig. 10.4)."""
    from ...plots.urban import urban_run

    return urban_run(outdir / "series.csv", result.meta, outdir)
