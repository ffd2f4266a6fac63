"""Monte Carlo statistics: rates with Wilson intervals, means with normal intervals."""

from __future__ import annotations

import math

import numpy as np

Z95 = 1.959963984540054


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval (95% by default) for k successes in n trials."""
    if n == 0:
        return (math.nan, math.nan)
    p = k / n
    den = 1 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, mid - half), min(1.0, mid + half))


def mean_interval(x, z: float = Z95) -> tuple[float, float, float]:
    """(mean, lo, hi): the mean and its normal 95% interval; nan for no data."""
    x = np.asarray(x, dtype=float)
    if x.size == 0:
        return (math.nan, math.nan, math.nan)
    m = float(x.mean())
    if x.size == 1:
        return (m, math.nan, math.nan)
    half = z * float(x.std(ddof=1)) / math.sqrt(x.size)
    return (m, m - half, m + half)


def aggregate(rows: list[dict], outcomes: tuple[str, ...]) -> list[dict]:
    """Per outcome: its rate with a Wilson interval, and the mean time of the runs that ended so.

    ``rows`` are summary rows with ``outcome`` and ``time`` (s). Returns rows of
    (metric, value, lo, hi, n) for printing and CSV."""
    n = len(rows)
    out = []
    for name in outcomes:
        times = [r["time"] for r in rows if r["outcome"] == name]
        lo, hi = wilson(len(times), n)
        out.append({"metric": f"P({name})", "value": len(times) / n if n else math.nan, "lo": lo, "hi": hi,
                    "n": len(times)})
        m, mlo, mhi = mean_interval(times)
        out.append({"metric": f"mean time | {name} (s)", "value": m, "lo": mlo, "hi": mhi, "n": len(times)})
    return out
