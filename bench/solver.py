"""Solver benchmark: the engine against a plain vectorised-numpy Jacobi value iteration.

Both solve the chapter 9 inspection problem (configs/ch9_inspection.yaml) to the same tolerance
on max |dV| per sweep, in this one process. Prints and writes (results/bench_solver.csv) sweeps,
seconds, the ratio, the largest difference between the two value tables, the engine's cell-control
backups per second and peak traced memory, plus an ablation of the engine's levers.

    python bench/solver.py                  # coarse grid (both finish) and the paper grid
    python bench/solver.py --grids coarse   # quick look
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from dubins_nav import config  # noqa: E402
from dubins_nav.mca import Chain, chain_law, value_iteration  # noqa: E402
from dubins_nav.pipeline import solve_value  # noqa: E402
from dubins_nav.problems import inspection  # noqa: E402
from dubins_nav.progress import SweepProgress  # noqa: E402

GRIDS = {
    "coarse": ["grid.r.points=50", "grid.phi.step=10*deg", "grid.alpha.step=10*deg"],
    "paper": [],
}


def jacobi_numpy(chain: Chain, tol: float, max_sweeps: int, V0: float, limit_s: float):
    """The baseline: synchronous (Jacobi) value iteration, all cells and controls at once in numpy.

    Per control u: V_u = dt_u + sum_moves p_u * V[target_u]; V = min_u V_u on free cells.
    Returns (V, sweeps, residual, seconds, finished).
    """
    n = chain.grid.size
    laws = [chain_law(chain, np.full(n, u)) for u in range(len(chain.controls))]
    free = ~chain.terminal.ravel()
    V = np.where(free, V0, chain.terminal_value.ravel())
    t0 = time.perf_counter()
    sweeps, residual = 0, math.inf
    while sweeps < max_sweeps and time.perf_counter() - t0 < limit_s:
        best = None
        for targets, probs, dt in laws:
            cand = dt + (probs * V[targets]).sum(axis=1)  # no absorbing ends in this problem
            best = cand if best is None else np.minimum(best, cand)
        new = np.where(free, best, V)
        residual = float(np.max(np.abs(new - V)))
        V = new
        sweeps += 1
        if residual < tol:
            break
    return V.reshape(chain.grid.shape), sweeps, residual, time.perf_counter() - t0, residual < tol


def traced(fn, *args, **kwargs):
    """Run fn, returning (result, peak traced bytes) (numpy allocations are traced)."""
    tracemalloc.start()
    tracemalloc.reset_peak()
    try:
        out = fn(*args, **kwargs)
        return out, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--grids", default="coarse,paper", help="comma list of: coarse, paper")
    ap.add_argument("--tol", type=float, default=1e-6)
    ap.add_argument("--baseline-limit", type=float, default=600.0, help="seconds before the baseline is stopped")
    ap.add_argument("--no-ablation", action="store_true")
    ap.add_argument("--out", default=str(ROOT / "results/bench_solver.csv"))
    args = ap.parse_args()
    import numba

    rows = []
    print(f"threads: {numba.get_num_threads()} (NUMBA_NUM_THREADS={os.environ.get('NUMBA_NUM_THREADS', 'unset')})")
    for gname in args.grids.split(","):
        cfg, _ = config.load(ROOT / "configs/ch9_inspection.yaml", GRIDS[gname] + [f"solver.tol={args.tol}"])
        grid = inspection.grid(cfg)
        chain = inspection.chain(cfg, grid)
        M = cfg.model.penalty
        n_free = int((~chain.terminal).sum())
        n_u = len(chain.controls)
        # warm the kernels (compile or load the cache) outside every timing
        value_iteration(chain, 1.0, 2)
        print(f"\n== {gname} grid {'x'.join(map(str, grid.shape))} ({grid.size:,} cells), tol {args.tol:g}")

        def engine():
            t0 = time.perf_counter()
            res = solve_value(lambda g: inspection.chain(cfg, g), grid, cfg.solver, M,
                              SweepProgress(quiet=True))
            return res, time.perf_counter() - t0

        (res, eng_s), eng_mem = traced(engine)
        eng_rate = res.stats.sweeps * n_free * n_u / res.stats.seconds
        print(f"engine   : {res.stats.sweeps:6d} sweeps (fine grid) {eng_s:8.1f} s  converged={res.stats.converged} "
              f"method={res.stats.method} est.error={res.stats.error_estimate:.2e} "
              f"{eng_rate / 1e6:.0f} M cell-control backups/s, peak traced {eng_mem / 2**20:.0f} MiB")
        (base, base_mem) = traced(jacobi_numpy, chain, args.tol, 10**7, 0.0, args.baseline_limit)
        Vb, b_sweeps, b_res, b_s, b_done = base
        diff = float(np.max(np.abs(Vb - res.V)))
        b_rate = b_sweeps * n_free * n_u / b_s
        print(f"baseline : {b_sweeps:6d} sweeps {b_s:8.1f} s  finished={b_done} residual={b_res:.2e} "
              f"{b_rate / 1e6:.1f} M backups/s, peak traced {base_mem / 2**20:.0f} MiB  (numpy Jacobi from V = 0)")
        ratio = b_s / eng_s
        print(f"ratio    : {'' if b_done else '>= '}{ratio:.1f}x faster; max |V_engine - V_baseline| = {diff:.2e}")
        rows.append(dict(grid=gname, cells=grid.size, method="engine (defaults)", sweeps=res.stats.sweeps,
                         seconds=round(eng_s, 3), converged=res.stats.converged, residual=res.stats.residual,
                         error_estimate=res.stats.error_estimate, backups_per_s=round(eng_rate),
                         peak_mib=round(eng_mem / 2**20, 1), ratio_vs_baseline=round(ratio, 2),
                         max_abs_diff_vs_baseline=diff))
        rows.append(dict(grid=gname, cells=grid.size, method="baseline numpy Jacobi, V0=0", sweeps=b_sweeps,
                         seconds=round(b_s, 3), converged=b_done, residual=b_res, error_estimate="",
                         backups_per_s=round(b_rate), peak_mib=round(base_mem / 2**20, 1),
                         ratio_vs_baseline=1.0, max_abs_diff_vs_baseline=0.0))
        if args.no_ablation:
            continue
        # each lever on its own, against plain lexicographic Gauss-Seidel from V = 0 on 1 thread
        threads = numba.get_num_threads()
        levers = [("GS lexicographic, 1 thread, V0=0", dict(init="zero", order="lexicographic", coarse_levels=0, extrapolate=False), 1),
                  ("GS lexicographic, 1 thread, V0=M", dict(init="above", order="lexicographic", coarse_levels=0, extrapolate=False), 1),
                  (f"GS zebra, {threads} threads, V0=M", dict(init="above", order="zebra", coarse_levels=0, extrapolate=False), threads),
                  (f"+ coarse-to-fine (2 levels)", dict(init="above", order="zebra", coarse_levels=2, extrapolate=False), threads),
                  (f"+ extrapolation (= defaults)", dict(init="above", order="zebra", coarse_levels=2, extrapolate=True), threads),
                  (f"defaults + 2 policy sweeps (MPI)", dict(policy_sweeps=2), threads)]
        for label, opts, th in levers:
            numba.set_num_threads(th)
            import dataclasses

            scfg = dataclasses.replace(cfg.solver, **opts)
            t0 = time.perf_counter()
            r = solve_value(lambda g: inspection.chain(cfg, g), grid, scfg, M, SweepProgress(quiet=True))
            s = time.perf_counter() - t0
            numba.set_num_threads(threads)
            print(f"  {label:38s} {r.stats.sweeps:6d} sweeps {s:7.1f} s  est.error={r.stats.error_estimate:.1e} "
                  f"max|dV vs engine|={np.max(np.abs(r.V - res.V)):.1e}")
            rows.append(dict(grid=gname, cells=grid.size, method=label, sweeps=r.stats.sweeps, seconds=round(s, 3),
                             converged=r.stats.converged, residual=r.stats.residual,
                             error_estimate=r.stats.error_estimate,
                             backups_per_s=round(r.stats.sweeps * n_free * n_u / r.stats.seconds),
                             peak_mib="", ratio_vs_baseline=round(b_s / s, 2),
                             max_abs_diff_vs_baseline=float(np.max(np.abs(Vb - r.V)))))
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with open(out, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    print(f"\nwrote {out}")


if __name__ == "__main__":
    main()
