#!/usr/bin/env python
"""Stored error estimates against the exact error, on the undiscounted tables (small grids).

Each table is solved as ``dubins-nav solve`` solves it (``pipeline.solve_min_time``, the config's
solver settings and the variants below) and compared with Howard's policy iteration on the same
chain, every policy evaluated by a sparse direct solve of the chain's one-step law
(``tests/conftest.py``: ``exact_tables``, policy iteration from the table's policy, then the
expected time of that policy; no sweep or stopping rule in it). A row is honest when
the actual error is not above the stored estimate; below 64 rounding units of the largest value
the estimate reads noise (docs/engine.md, Stopping), and the direct solve's own rounding is of
that size, so such rows are marked ``rounding``.

    NUMBA_NUM_THREADS=2 .venv/bin/python bench/honesty.py [--quick]

Writes results/bench_honesty.csv; exits 1 if a row above the rounding level is not honest.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from conftest import exact_tables  # noqa: E402
from dubins_nav import config  # noqa: E402
from dubins_nav.pipeline import solve_min_time  # noqa: E402
from dubins_nav.progress import SweepProgress  # noqa: E402
from results import write_csv  # noqa: E402  (bench/results.py)

# the planar tables also at the configs' own (paper) grids, 101 x 72: direct solves of 7,272 cells
PLANAR = [["grid.r.points=31", "grid.phi.step=15*deg"], ["grid.r.points=41", "grid.phi.step=10*deg"],
          ["grid.r.points=61", "grid.phi.step=7.5*deg"], []]
SPATIAL = [["grid.r.points=24", "grid.phi.step=15*deg", "grid.alpha.step=15*deg"],
           ["grid.r.points=30", "grid.phi.step=10*deg", "grid.alpha.step=10*deg"]]
FOUR = [["grid.r_w.points=11", "grid.r_o.points=11", "grid.phi_w.step=30*deg", "grid.phi_o.step=30*deg"]]
TAILCHASE = [["grid.r.points=30", "grid.phi.step=15*deg", "grid.alpha.step=15*deg"]]
# (problem, config, grids, role): the tailchase tables by role (the red role's slow mixing;
# chapter 4's stiff noise), before any avoidance pass
TABLES = [("obstacle", "configs/ch5_obstacle.yaml", PLANAR, None),
          ("obstacle", "configs/ch8_obstacle_safe.yaml", PLANAR, None),
          ("waypoint", "configs/ch5_waypoint.yaml", PLANAR, None),
          ("waypoint", "configs/ch8_waypoint_wind.yaml", PLANAR, None),
          ("inspection", "configs/ch9_inspection.yaml", SPATIAL, None),
          ("tailchase", "configs/ch7_tailchase.yaml", TAILCHASE, "red"),
          ("tailchase", "configs/ch7_tailchase.yaml", TAILCHASE, "blue"),
          ("tailchase", "configs/ch4_tailchase.yaml", TAILCHASE, "red"),
          ("navigation", "configs/demo/navigation.yaml", FOUR, None)]
VARIANTS = {"defaults": [], "value iteration": ["solver.policy_iteration=false"],
            "no coarse levels": ["solver.coarse_levels=0"], "no BiCGSTAB": ["solver.krylov=false"]}
ROUNDING = 64 * np.finfo(np.float64).eps


def check(problem: str, path: str, sets: list[str], role: str | None) -> list[dict]:
    """Rows (value, time) of one solve against exact policy iteration."""
    module = importlib.import_module(f"dubins_nav.problems.{problem}")
    cfg, _ = config.load(ROOT / path, sets, problem)
    grid = module.grid(cfg)
    if role is None:
        def chain_for(g):
            return module.chain(cfg, g)
        mirror = module.mirror(cfg, grid) if hasattr(module, "mirror") else None
    else:
        def chain_for(g):
            return module.role_chain(cfg, g, role)
        mirror = module.mirror(cfg, grid, role)
    above = cfg.model.penalty if hasattr(cfg.model, "penalty") else module.upper_time(cfg)
    t0 = time.perf_counter()
    sol = solve_min_time(chain_for, grid, cfg.solver, above, SweepProgress(quiet=True), mirror=mirror)
    solve_s = time.perf_counter() - t0
    chain = chain_for(grid)
    V, T, policies = exact_tables(chain, sol.value.policy)
    rows = []
    for name, res, exact in (("value", sol.value, V), ("time", sol.time, T)):
        ok = np.isfinite(exact)
        actual = float(np.abs(res.V.ravel() - exact)[ok].max())
        est = float(res.stats.error_estimate)
        noise = actual <= ROUNDING * float(np.abs(exact[ok]).max())
        rows.append(dict(config=Path(path).name + (f" {role}" if role else ""),
                         grid="x".join(map(str, grid.shape)), dataset=name,
                         method=res.stats.method, sweeps=res.stats.sweeps, tol=res.stats.tolerance,
                         estimate=est, actual=actual, ratio=est / actual if actual > 0 else np.inf,
                         exact_policies=policies, solve_s=round(solve_s, 2),
                         verdict="honest" if actual <= est else "rounding" if noise else "NOT HONEST"))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the smallest grid of each table, defaults only")
    ap.add_argument("--out", default=str(ROOT / "results/bench_honesty.csv"))
    args = ap.parse_args()
    rows = []
    for problem, path, grids, role in TABLES:
        for sets in grids[:1] if args.quick else grids:
            for variant, extra in VARIANTS.items():
                if args.quick and extra:
                    continue
                for row in check(problem, path, sets + extra, role):
                    row["variant"] = variant
                    rows.append(row)
                    print(f"{row['config']:28s} {row['grid']:12s} {variant:16s} {row['dataset']:5s} "
                          f"{row['sweeps']:5d} sweeps  estimate {row['estimate']:.1e}  actual {row['actual']:.1e}  "
                          f"{row['verdict']}", flush=True)
    out = Path(args.out)
    write_csv(rows, out)
    bad = [r for r in rows if r["verdict"] == "NOT HONEST"]
    noise = sum(r["verdict"] == "rounding" for r in rows)
    print(f"{len(rows)} estimates: {len(bad)} below the actual error, {noise} more at rounding level; wrote {out}")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
