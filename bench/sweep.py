#!/usr/bin/env python
"""Per-sweep cost of the engine's kernels against the reference Gauss-Seidel kernel, same process.

One sweep of each kernel on the same chain and values, on 1 thread and on every thread numba has
(NUMBA_NUM_THREADS), in rounds that visit every kernel in turn (the median over rounds, so a
noisy neighbour slows all kernels alike), forward sweeps in even rounds and backward ones in odd
rounds, as a solve alternates them (a backward sweep can cost more: docs/engine.md); a kernel's
time is the mean of its forward and its backward median:

- ``reference``: the point Gauss-Seidel kernel the project started from (``mca/gauss_seidel.py``,
  ``solver.method: gauss-seidel``), the baseline of the ratios;
- ``point``: one sweep of ``solver.method: point``, the same point Gauss-Seidel sweep by the
  kernel specialised for the stencil form (``mca/point.py``; on the product form, its line
  kernel's point pass);
- ``point, zebra``: the same with ``solver.order: zebra`` (even slabs of the first axis, then odd
  ones, each half in parallel: another sweep order, the reference's own on several threads);
- ``line``: one sweep of ``solver.method: line`` as value iteration runs it (every line axis,
  controls chosen);
- ``line, one policy``: one sweep of a policy's evaluation (the time table) as the solver runs it,
  on the stencil form's fixed operator of that policy (``mca/fixed.py``; the product form has no
  other);
- ``point, mirror half`` and ``line, one policy, mirror half``: the same two on the problem's
  mirror half (``mca/mirror.py``), the sweep of the whole table that a solve runs where the
  problem is mirror-symmetric (the reference has no mirror ends and sweeps the whole grid); the
  ns a cell of these rows count the whole grid's cells.

The point and line sweeps run in the solver's default order: lexicographic in wavefront tiles on
the 3-D grid, zebra slabs on the 4-D one.

Cases: the paper inspection grid (100 x 72 x 72, stencil form) and a 4-D navigation grid
(product form; 51 x 36 x 51 x 36 by default). Writes results/bench_sweep.csv. A bench, not a
test: the sweeps do not converge anything here. They start from one of two states
(``--values``): ``random`` (values uniform in [0, 100), a random policy: every control choice a
coin toss, which slows the kernels that branch on it, the reference most: 21.7 against 14.8 ms
a sweep on the inspection grid, 1 thread) or ``solved`` (the problem's values and policy by the
line method to 1,000 x the config's tolerance: the smooth values and coherent policy a solve
sweeps, the state the ratios are meant for); the default runs both.

    NUMBA_NUM_THREADS=2 .venv/bin/python bench/sweep.py [--rounds 8] [--quick] [--values solved]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from dubins_nav import config  # noqa: E402
from dubins_nav.mca import gauss_seidel, optimal_value  # noqa: E402
from dubins_nav.mca.operator import Operator  # noqa: E402
from dubins_nav.problems import inspection, navigation  # noqa: E402
from results import write_csv  # noqa: E402  (bench/results.py)

CASES = {
    # name: (config, --set overrides, quick overrides, problem module)
    "inspection": ("configs/ch9_inspection.yaml", [],
                   ["grid.r.points=30", "grid.phi.step=15*deg", "grid.alpha.step=15*deg"], inspection),
    "navigation": ("configs/ch11_navigation.yaml",
                   ["grid.r_w.points=51", "grid.r_o.points=51", "grid.phi_w.step=10*deg",
                    "grid.phi_o.step=10*deg"],
                   ["grid.r_w.points=11", "grid.r_o.points=11", "grid.phi_w.step=30*deg",
                    "grid.phi_o.step=30*deg"], navigation),
}


def start_state(chain, cfg, values: str, rng) -> tuple[np.ndarray, np.ndarray, str]:
    """The values (N,) and policy (N,) int8 the sweeps start from (``--values``), and how they came."""
    n = chain.grid.size
    if values == "random":
        policy = rng.integers(0, len(chain.controls), n).astype(np.int8)
        V = np.where(chain.terminal.ravel(), chain.terminal_value.ravel(), rng.uniform(0.0, 100.0, n))
        return V, policy, "uniform in [0, 100), a random policy"
    s = cfg.solver
    tol = s.tol * 1e3
    t0 = time.perf_counter()
    res = optimal_value(chain, tol, s.max_sweeps, order=s.order, extrapolate=s.extrapolate, method="line",
                          stop="error", krylov=s.krylov, policy_iteration=s.policy_iteration)
    how = f"solved by the line method to tol {tol:g}: {res.stats.sweeps} sweeps, {time.perf_counter() - t0:.1f} s"
    return res.V.ravel().copy(), res.policy.ravel().astype(np.int8), how


def kernels_of(chain, V: np.ndarray, policy: np.ndarray) -> tuple[dict, int]:
    """The sweeps to time from values ``V`` and ``policy`` (each kernel sweeps its own copy of the
    policy, all of them one shared value array); and the cell count."""
    import numba

    op = Operator.of(chain)
    n = chain.grid.size
    V = V.copy()
    args = chain.kernel_args
    one = Operator.of(chain, policy) if op.form == "stencil" else op

    def par() -> bool:
        return numba.get_num_threads() > 1

    def reference(forward):
        p = policy.copy()
        if par():
            gauss_seidel.sweep_zebra(V, p, True, *args, forward)   # args end with the slab axis
        else:
            gauss_seidel.sweep(V, p, True, *args, forward)

    def point(forward):
        op.point(V, policy.copy(), True, forward, op.zebra_ok("auto"))

    def point_zebra(forward):
        op.point(V, policy.copy(), True, forward, op.zebra_ok("zebra"))

    def line(forward):
        op.relax(V, policy.copy(), True, forward, op.zebra_ok("auto"))

    def line_one(forward):
        if one is op:
            op.relax(V, policy.copy(), False, forward, par())
        else:
            one.relax(V, None, False, forward, one.zebra_ok("auto"))

    return {"reference": reference, "point": point, "point, zebra": point_zebra, "line": line,
            "line, one policy": line_one}, n


def half_kernels(cfg, module, grid, V: np.ndarray, policy: np.ndarray) -> dict:
    """The point and one-policy sweeps of ``kernels_of`` as a solve runs them on a mirror-symmetric
    problem: on the mirror half (mca/mirror.py), from the half of ``V`` and ``policy``; {} where
    there is none."""
    mirror = module.mirror(cfg, grid) if hasattr(module, "mirror") else None
    if mirror is None:
        return {}
    half = mirror.half(grid)
    keep = np.arange(half.axes[mirror.axis].n)
    Vh, ph = (np.take(a.reshape(grid.shape), keep, axis=mirror.axis).ravel() for a in (V, policy))
    sweeps, _ = kernels_of(mirror.mark(module.chain(cfg, half)), Vh, ph)
    return {f"{k}, mirror half": sweeps[k] for k in ("point", "line, one policy")}


def _per_sweep(times: list[float]) -> float:
    """Seconds a sweep from rounds that alternate forward (even) and backward (odd) sweeps: the
    mean of the two directions' medians, half a forward and backward pair."""
    return float(np.median(times[0::2]) + np.median(times[1::2])) / 2


def main() -> None:
    import numba

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=",".join(CASES), help=f"comma list of: {', '.join(CASES)}")
    ap.add_argument("--rounds", type=int, default=8,
                    help="rounds over every kernel (the medians of the forward and backward ones averaged)")
    ap.add_argument("--quick", action="store_true", help="small grids: check that everything runs")
    ap.add_argument("--values", choices=["solved", "random", "both"], default="both",
                    help="the state the sweeps start from: the problem's solution (to 1,000 x its tol), "
                         "random values and policy, or both in turn")
    ap.add_argument("--out", default=str(ROOT / "results/bench_sweep.csv"))
    args = ap.parse_args()
    cases = [c.strip() for c in args.cases.split(",") if c.strip()]
    for c in cases:
        if c not in CASES:
            ap.error(f"unknown case {c!r}; expected some of {', '.join(CASES)}")
    most = numba.get_num_threads()
    print(f"bench/sweep.py  {time.strftime('%Y-%m-%d %H:%M:%S UTC', time.gmtime())}  threads 1 and {most} "
          f"(NUMBA_NUM_THREADS={os.environ.get('NUMBA_NUM_THREADS', 'unset')}), cpus {os.cpu_count()}, "
          f"load {os.getloadavg()[0]:.2f}; {args.rounds} rounds, the forward and backward medians averaged")
    rows = []
    rng = np.random.default_rng(0)
    for name in cases:
        path, sets, quick, module = CASES[name]
        cfg, _ = config.load(ROOT / path, sets + (quick if args.quick else []))
        grid = module.grid(cfg)
        chain = module.chain(cfg, grid)
        shape = "x".join(map(str, grid.shape))
        print(f"== {name}: {shape} ({grid.size:,} cells, {len(chain.controls)} controls)")
        for values in (["solved", "random"] if args.values == "both" else [args.values]):
            V, policy, how = start_state(chain, cfg, values, rng)
            print(f"  from {values} values ({how})", flush=True)
            sweeps, n = kernels_of(chain, V, policy)
            sweeps.update(half_kernels(cfg, module, grid, V, policy))
            rows += _time_kernels(name, shape, values, sweeps, n, args.rounds, most)
        numba.set_num_threads(most)
    out = Path(args.out)
    write_csv(rows, out)
    print(f"wrote {out}")


def _time_kernels(name: str, shape: str, values: str, sweeps: dict, n: int, rounds: int, most: int) -> list[dict]:
    """Each kernel's seconds a sweep on 1 and ``most`` threads, in rounds over all of them; rows."""
    import numba

    rows = []
    for threads in sorted({1, most}):
        numba.set_num_threads(threads)
        for fn in sweeps.values():      # compile or load, and warm the caches
            fn(True)
            fn(False)
        times: dict[str, list[float]] = {k: [] for k in sweeps}
        for r in range(rounds):
            for k, fn in sweeps.items():
                t0 = time.perf_counter()
                fn(r % 2 == 0)              # forward and backward sweeps in turn, as a solve runs them
                times[k].append(time.perf_counter() - t0)
        ref = _per_sweep(times["reference"])
        for k, ts in times.items():
            t = _per_sweep(ts)
            rows.append(dict(case=name, grid=shape, cells=n, values=values, threads=threads, kernel=k,
                             ms_per_sweep=round(t * 1e3, 3), ns_per_cell=round(t / n * 1e9, 2),
                             speedup_vs_reference=round(ref / t, 3)))
            print(f"  {threads} thread{'s' if threads > 1 else ' '}  {k:<31} {t * 1e3:9.2f} ms a sweep "
                  f"{t / n * 1e9:7.1f} ns a cell   x{ref / t:5.2f} the reference", flush=True)
    return rows


if __name__ == "__main__":
    main()
