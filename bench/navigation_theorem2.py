"""Theorem 2 (11.40) against the continuous closed loop: from sampled states, Monte Carlo of the
UAV (exact Dubins arcs, the table's control at the nearest cell, held over ``--dt``: the package's
``dubins_nav.closed_loop``, as ``dubins-nav tables check`` flies it) and one Brownian
obstacle (11.4)-(11.5), until r_w <= R_min or r_o <= d, against P = H / M of the table (multilinear
at the start state). The chain's own Monte Carlo matches P to sampling error
(tests/test_navigation.py); this measures the discretisation error of the table and of the
sampled control. Prints and writes results/navigation_theorem2.csv.

Usage: .venv/bin/python bench/navigation_theorem2.py [--table tables/ch11_navigation.h5] [--starts 8] [--runs 2000]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from results import write_csv  # bench/results.py (the script's folder is on sys.path)
ROOT = Path(__file__).resolve().parents[1]


def closed_loop(table, start, runs, dt, max_time, seed):
    """Fraction of runs ending in the collision set, its standard error, the mean time and the
    unfinished runs: the package's closed loop (dubins_nav/closed_loop.py, `tables check`)."""
    from dubins_nav import closed_loop as cl

    codes, times = cl.simulate(cl.Study(str(table), (tuple(start),), runs, dt, max_time), seed)
    p = float((codes == cl.COLLISION).mean())
    return p, math.sqrt(max(p * (1 - p), 1e-12) / runs), float(times.mean()), int((codes == cl.RUNNING).sum())


def main() -> None:
    from dubins_nav.control.navigation import load_navigation_table

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", default=str(ROOT / "tables/ch11_navigation.h5"))
    ap.add_argument("--starts", type=int, default=8)
    ap.add_argument("--runs", type=int, default=2000)
    ap.add_argument("--dt", type=float, default=0.01)
    ap.add_argument("--max-time", type=float, default=120.0)
    ap.add_argument("--out", default=str(ROOT / "results/navigation_theorem2.csv"))
    a = ap.parse_args()
    t = load_navigation_table(a.table, hazard=True)
    rng = np.random.default_rng(2)
    P = t.hazard / t.penalty
    rows = []
    while len(rows) < a.starts:
        start = (rng.uniform(0.3, 1.8), rng.uniform(-math.pi, math.pi), rng.uniform(0.2, 0.8),
                 rng.uniform(-0.6, 0.6))
        p_table = float(t.grid.lookup(P, np.array(start), "linear"))
        T_table = float(t.grid.lookup(t.value - t.hazard, np.array(start), "linear"))
        if not 0.05 < p_table < 0.95:
            continue
        p, se, T, alive = closed_loop(a.table, start, a.runs, a.dt, a.max_time, len(rows))
        rows.append({"r_w": start[0], "phi_w": start[1], "r_o": start[2], "phi_o": start[3], "P_table": p_table,
                     "P_monte_carlo": p, "se": se, "T_table": T_table, "T_monte_carlo": T,
                     "unfinished": alive, "runs": a.runs, "dt": a.dt})
        print(f"start r_w {start[0]:.2f} phi_w {start[1]:+.2f} r_o {start[2]:.2f} phi_o {start[3]:+.2f}: "
              f"P table {p_table:.3f}, closed loop {p:.3f} +- {se:.3f}; T table {T_table:.1f} s, closed loop {T:.1f} s")
    err = np.array([r["P_monte_carlo"] - r["P_table"] for r in rows])
    print(f"mean P error {err.mean():+.3f}, largest |error| {np.abs(err).max():.3f} over {len(rows)} starts "
          f"(table {a.table}, grid {'x'.join(map(str, t.grid.shape))})")
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_csv(rows, out)  # bench/results.py: + date, commit, machine


if __name__ == "__main__":
    main()
