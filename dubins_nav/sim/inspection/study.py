"""A study's statistics (section 9.6: per mode and paired) and its plots (Figs. 9.9, 9.11)."""

from __future__ import annotations

import math

import numpy as np

from .schema import MODES

LONG_TIME = 700.0
"""Section 9.6.2 / Fig. 9.9: the runs that took longer than 700 s (s)."""


def plot_many(rows: list[dict], outdir):
    """Figs. 9.9 / 9.11: histograms of the time to inspect all reds and of the expected time left after
    the next-to-last inspection, sequential (thin) vs dynamic (thick)."""
    from ...plots.inspection import study_histograms

    return study_histograms(rows, outdir / "study.png", LONG_TIME)


def extra_stats(rows: list[dict]) -> list[dict]:
    """Per mode and paired statistics of a study (see :func:`study_stats`)."""
    return study_stats(rows, LONG_TIME)


def _std_interval(x: np.ndarray) -> tuple[float, float, float]:
    """Sample std (ddof 1) with its 95% chi-square interval (normal data)."""
    from scipy.stats import chi2

    n = x.size
    if n < 2:
        return (math.nan, math.nan, math.nan)
    s = float(x.std(ddof=1))
    return (s, s * math.sqrt((n - 1) / chi2.ppf(0.975, n - 1)), s * math.sqrt((n - 1) / chi2.ppf(0.025, n - 1)))


def study_stats(rows: list[dict], long_time: float = LONG_TIME) -> list[dict]:
    """Section 9.6's statistics of a study, as (metric, value, lo, hi, n) rows with 95% intervals.

    Per mode: the time to inspect all reds (mean, std, max; timeouts count at max_time, so then the mean
    is a lower bound), the runs over ``long_time`` (count, Wilson interval of the fraction), the mean
    without them (Fig. 9.9b), the expected time left right after the next-to-last inspection (the
    right panels of Figs. 9.9 / 9.11), switches. Paired (same red trajectories): dynamic minus sequential
    (paired normal interval), and the runs in which dynamic switched at least once (section 9.6.3).
    """
    from ..stats import mean_interval, wilson

    if not rows:
        return []
    m = int(rows[0]["reds"])
    modes = [md for md in MODES if f"{md}_time" in rows[0]]
    out: list[dict] = []

    def add(metric, value, lo=math.nan, hi=math.nan, n=len(rows)):
        out.append({"metric": metric, "value": value, "lo": lo, "hi": hi, "n": n})

    def col(name, subset=None):
        rr = rows if subset is None else [r for r, keep in zip(rows, subset) if keep]
        return np.array([float(r[name]) for r in rr], dtype=float)

    for md in modes:
        t = col(f"{md}_time")
        mean, lo, hi = mean_interval(t)
        add(f"{md}: mean time to inspect all (s)", mean, lo, hi, t.size)
        add(f"{md}: std time (s)", *_std_interval(t), t.size)
        add(f"{md}: max time (s)", float(t.max()))
        k = int((t > long_time).sum())
        lo, hi = wilson(k, t.size)
        add(f"{md}: runs over {long_time:g} s", k, lo * t.size, hi * t.size, t.size)
        timeouts = int(sum(r[f"{md}_outcome"] == "timeout" for r in rows))
        lo, hi = wilson(timeouts, t.size)
        add(f"{md}: P(timeout)", timeouts / t.size, lo, hi, t.size)
        short = t[t <= long_time]
        mean, lo, hi = mean_interval(short)
        add(f"{md}: mean time, runs <= {long_time:g} s (s)", mean, lo, hi, short.size)
        add(f"{md}: std time, runs <= {long_time:g} s (s)", *_std_interval(short), short.size)
        if m >= 2:
            c = col(f"{md}_cost{m - 1}")
            c = c[np.isfinite(c)]
            mean, lo, hi = mean_interval(c)
            add(f"{md}: expected time left after inspection {m - 1} (s)", mean, lo, hi, c.size)
            add(f"{md}: std expected time left after inspection {m - 1} (s)", *_std_interval(c), c.size)
        sw = col(f"{md}_switches")
        add(f"{md}: mean switches per run", *mean_interval(sw), sw.size)
        add(f"{md}: max switches between two inspections", float(col(f"{md}_max_switches").max()))
    if set(modes) == {"sequential", "dynamic"}:
        ts, td = col("sequential_time"), col("dynamic_time")
        d = td - ts
        add("dynamic - sequential: mean time difference (s)", *mean_interval(d), d.size)
        k = int((d < 0).sum())
        lo, hi = wilson(k, d.size)
        add("dynamic faster than sequential (fraction)", k / d.size, lo, hi, d.size)
        add("dynamic equal to sequential (fraction)", float((d == 0).mean()))
        switched = col("dynamic_switches") > 0
        k = int(switched.sum())
        lo, hi = wilson(k, d.size)
        add("dynamic switched at least once (fraction)", k / d.size, lo, hi, d.size)
        if k:
            for md in modes:
                add(f"{md}: mean time, runs where dynamic switched (s)", *mean_interval(col(f"{md}_time", switched)), k)
                add(f"{md}: std time, runs where dynamic switched (s)", *_std_interval(col(f"{md}_time", switched)), k)
                if m >= 2:
                    c = col(f"{md}_cost{m - 1}", switched)
                    c = c[np.isfinite(c)]
                    add(f"{md}: expected time left after inspection {m - 1}, runs where dynamic switched (s)",
                        *mean_interval(c), c.size)
    return out
