"""Solver benchmark: today's engine (Gauss-Seidel, residual stop) against the new default (line
relaxation, error stop), and a peer library (pymdptoolbox).

What it measures, one process, paper resolution (``--quick``: small grids, to check it runs):

* cases: ``inspection`` (configs/ch9_inspection.yaml), ``ch7-red`` and ``ch7-blue`` (the two role
  chains of configs/ch7_tailchase.yaml, no avoidance iteration), ``ch4-red`` (configs/ch4_tailchase.yaml,
  sigma = 10, the stiff one), ``obstacle`` (the 2-D table of configs/ch5_obstacle.yaml) and
  ``navigation`` (configs/ch11_navigation.yaml on a reduced 4-D grid, see NAV_REDUCED);
* each case is solved by ``pipeline.solve_min_time`` (the value, then the expected time of its
  policy) once per method: ``baseline`` = ``method=gauss-seidel, stop=residual`` (the
  engine the project started from), ``point`` = the same settings with ``method=point`` (the
  same point sweeps by the specialised kernel of mca/point.py, lexicographic on any number of
  threads and on the mirror half), ``line`` = line relaxation and the error stop, the value by
  policy iteration (``vi``: plain value iteration), the time table by BiCGSTAB over sweep pairs
  where the config keeps ``krylov`` on (the default), ``sweeps`` = the same with ``krylov=false``
  (plain line sweeps), ``policy-sweeps`` = ``line`` with modified policy iteration (``policy_sweeps=2``),
  ``whole`` = ``line`` on the whole grid of a mirror-symmetric case (``solver.mirror=false``;
  ``line`` solves every case but the 2-D obstacle table on its mirror half, mca/mirror.py); every
  other solver setting is the config's (tolerance, coarse levels, extrapolation);
* per case x method: fine-grid sweeps (and the coarse-level sweeps before them), seconds, converged,
  the solver's error estimate, the last sweep's max|dV|, the peak memory (tracemalloc peak over the
  whole solve_min_time call: numpy and Python allocations, and numba's, whose runtime reports its
  arrays to tracemalloc too), and the max |difference| of the value and time tables against the
  baseline's and the line method's. The seconds come from a run without tracemalloc, the peak
  from a second run of the same solve under it (``--no-memory``: none): tracing costs ~1 us an
  allocation (18 ns without), and the line kernels' scratch arrays, a few per tile and slab, made
  the inspection solve 1.5x slower under it (3.37 against 2.20 s, alternated in one process),
  the baseline's kernel, which allocates once a slab, far less;
* a per-solve wall-clock limit (``--baseline-limit`` for the baseline, ``--limit`` for the others):
  a short probe measures the seconds per fine sweep and the solve gets ``max_sweeps = limit / rate``;
  a solve that stops there is reported as "not converged after N sweeps / S s" with its per-sweep
  rate, and an extrapolation of the sweeps still needed (from the residual's contraction, labelled
  "extrapolated"); a watchdog aborts a solve that runs past 2 x its limit + 60 s;
* the peer: pymdptoolbox's ``ValueIteration`` (synchronous value iteration on scipy.sparse CSR
  matrices) on the identical inspection MDP, discount 1, epsilon = tol (its stop: the span
  max - min of V_k - V_{k-1} below epsilon; terminal states are absorbing with dV = 0, so the span
  bounds max|dV| from above: at least as strict as the baseline's residual stop), run in chunks so
  a wall-clock limit (``--baseline-limit``) applies; its ``mdptoolbox.util.check`` (which builds
  dense S x S matrices) is bypassed inside this script. It runs once, under tracemalloc: its few
  allocations an iteration (a vector per control) cost microseconds of a 15 ms iteration.

Numba is compiled (or its cache loaded) outside every timing by solving each case on a tiny grid
with every method first. Results go to results/bench_solver.csv, one row per case x method (and one
for the peer), rewritten after every row so partial runs keep what finished.

    make bench                                  # = .venv/bin/python bench/solver.py
    NUMBA_NUM_THREADS=2 .venv/bin/python bench/solver.py --baseline-limit 240 > results/bench_solver.log 2>&1
    .venv/bin/python bench/solver.py --quick    # small grids: checks that everything runs (~1-2 min)
    .venv/bin/python bench/solver.py --cases inspection,obstacle --methods baseline,line,point
    .venv/bin/python bench/solver.py --no-peer --threads 1
"""

from __future__ import annotations

import argparse
import contextlib
import io
import dataclasses
import math
import os
import resource
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from dubins_nav import config  # noqa: E402
from dubins_nav.mca import chain_law, optimal_value  # noqa: E402
from dubins_nav.pipeline import solve_min_time  # noqa: E402
from dubins_nav.problems import inspection, navigation, obstacle, tailchase  # noqa: E402
from results import write_csv  # noqa: E402  (bench/results.py)

NAV_REDUCED = ["grid.r_w.points=21", "grid.r_o.points=21", "grid.phi_w.step=20*deg",
               "grid.phi_o.step=20*deg", "solver.coarse_levels=0"]
REL_QUICK = ["grid.r.points=30", "grid.phi.step=15*deg", "grid.alpha.step=15*deg"]
REL_TINY = ["grid.r.points=12", "grid.phi.step=20*deg", "grid.alpha.step=20*deg"]


CASES = {
    # name: (config, --set overrides, quick overrides, tiny overrides (warm-up), chain(cfg, grid), grid(cfg)
    # [, mirror(cfg, grid): the problem's reflection symmetry, which solver.mirror then uses])
    "inspection": ("configs/ch9_inspection.yaml", [], REL_QUICK, REL_TINY,
                   lambda cfg, g: inspection.chain(cfg, g), inspection.grid, inspection.mirror),
    "ch7-red": ("configs/ch7_tailchase.yaml", [], REL_QUICK, REL_TINY,
                lambda cfg, g: tailchase.role_chain(cfg, g, "red"), tailchase.grid,
                lambda cfg, g: tailchase.mirror(cfg, g, "red")),
    "ch7-blue": ("configs/ch7_tailchase.yaml", [], REL_QUICK, REL_TINY,
                 lambda cfg, g: tailchase.role_chain(cfg, g, "blue"), tailchase.grid,
                 lambda cfg, g: tailchase.mirror(cfg, g, "blue")),
    "ch4-red": ("configs/ch4_tailchase.yaml", [], REL_QUICK, REL_TINY,
                lambda cfg, g: tailchase.role_chain(cfg, g, "red"), tailchase.grid,
                lambda cfg, g: tailchase.mirror(cfg, g, "red")),
    "obstacle": ("configs/ch5_obstacle.yaml", [], ["grid.r.points=40", "grid.phi.step=10*deg"],
                 ["grid.r.points=12", "grid.phi.step=30*deg"],
                 lambda cfg, g: obstacle.chain(cfg, g), obstacle.grid),
    "navigation": ("configs/ch11_navigation.yaml", NAV_REDUCED,
                   ["grid.r_w.points=11", "grid.r_o.points=11", "grid.phi_w.step=30*deg",
                    "grid.phi_o.step=30*deg"],
                   ["grid.r_w.points=8", "grid.r_o.points=8", "grid.phi_w.step=45*deg",
                    "grid.phi_o.step=45*deg"],
                   lambda cfg, g: navigation.chain(cfg, g), navigation.grid, navigation.mirror),
}
METHODS = {"baseline": dict(method="gauss-seidel", stop="residual", policy_sweeps=0, krylov=False),
           "point": dict(method="point", stop="residual", policy_sweeps=0, krylov=False),
           "line": dict(method="line", stop="error", policy_sweeps=0),
           "vi": dict(method="line", stop="error", policy_sweeps=0, policy_iteration=False),
           "sweeps": dict(method="line", stop="error", policy_sweeps=0, krylov=False),
           "policy-sweeps": dict(method="line", stop="error", policy_sweeps=2, policy_iteration=False),
           "whole": dict(method="line", stop="error", policy_sweeps=0, mirror=False)}


class _Timeout(Exception):
    """Raised by the watchdog progress callback: the solve ran far past its limit."""


class Watch:
    """A progress object for solve_min_time: records each stage (sweeps, last max|dV|, seconds,
    the residual history), prints a heartbeat line every ``beat`` s, and raises _Timeout once a
    stage has run ``hard`` seconds."""

    def __init__(self, hard: float, label: str, beat: float = 60.0):
        self.hard, self.label, self.beat = hard, label, beat
        self.stages: list[dict] = []

    @contextlib.contextmanager
    def stage(self, name: str, max_sweeps: int, tol: float):
        st = {"name": name, "sweeps": 0, "residual": math.inf, "seconds": 0.0, "history": []}
        self.stages.append(st)
        t0 = time.perf_counter()
        said = [t0]

        def cb(sweeps: int, residual: float) -> None:
            st["sweeps"], st["residual"] = sweeps, residual
            st["history"].append(residual)
            now = time.perf_counter()
            if now - said[0] >= self.beat:
                said[0] = now
                print(f"    ... {self.label} {name}: sweep {sweeps}, max|dV| {residual:.2e}, "
                      f"{now - t0:.0f} s", file=sys.stderr, flush=True)
            if now - t0 > self.hard:
                raise _Timeout(f"{name}: {sweeps} sweeps, {now - t0:.0f} s")

        try:
            yield cb
        finally:
            st["seconds"] = time.perf_counter() - t0

    def log(self, message: str) -> None:
        print(f"    {message}", file=sys.stderr, flush=True)


def extrapolate_sweeps(history: list[float], tol: float, window: int = 200) -> float:
    """Sweeps still needed for max|dV| to reach ``tol`` at the contraction rate of the last
    ``window`` sweeps (geometric mean of the ratios, on sweeps of the same direction); nan if unknown."""
    h = [x for x in history if x > 0 and math.isfinite(x)]
    if len(h) < 20:
        return math.nan
    w = min(window, len(h) - 1)
    w -= w % 2  # forward and backward sweeps differ: compare like with like
    if w < 2:
        return math.nan
    rho = (h[-1] / h[-1 - w]) ** (1.0 / w)
    if h[-1] <= tol:
        return 0.0
    if not 0 < rho < 1:
        return math.inf
    return math.log(tol / h[-1]) / math.log(rho)


def probe_rate(chain, solver, n: int = 10) -> float:
    """Seconds per fine sweep of ``solver.method`` on ``chain``."""
    r = optimal_value(chain, 0.0, n, V0=0.0, order=solver.order, extrapolate=False, method=solver.method,
                        stop="residual")
    return r.stats.seconds / max(r.stats.sweeps, 1)


def run_case(name: str, cfg, chain_for, grid, method: str, limit: float, mirror=None,
             memory: bool = True) -> tuple[dict, object]:
    """One solve_min_time of ``cfg`` by ``method`` under a wall-clock ``limit`` per solve (on the
    mirror half where ``mirror`` is given and the method uses it), timed without tracemalloc; with
    ``memory`` a second, untimed run of the same solve gives the tracemalloc peak."""
    solver = dataclasses.replace(cfg.solver, **METHODS[method])
    rate = probe_rate(chain_for(grid), solver)
    cap = max(50, int(limit / rate)) if rate > 0 else solver.max_sweeps
    capped = cap < solver.max_sweeps
    solver = dataclasses.replace(solver, max_sweeps=min(cap, solver.max_sweeps))
    M = cfg.model.penalty

    def once(watch):
        try:
            return solve_min_time(chain_for, grid, solver, M, watch, mirror=mirror), ""
        except _Timeout as exc:
            return None, str(exc)

    watch = Watch(2 * limit + 60, f"{name}/{method}")
    t0 = time.perf_counter()
    sol, aborted = once(watch)
    wall = time.perf_counter() - t0
    peak = math.nan
    if memory:
        tracemalloc.start()
        tracemalloc.reset_peak()
        again, _ = once(Watch(2 * limit + 60, f"{name}/{method} (memory)"))
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        del again
    value_stages = [s for s in watch.stages if "value" in s["name"].split()]
    time_stages = [s for s in watch.stages if s not in value_stages]
    row = dict(case=name, grid="x".join(map(str, grid.shape)), cells=grid.size, method=method,
               engine=f"{solver.method}/{solver.stop}", tol=solver.tol, time_tol=solver.time_tol or solver.tol,
               probe_s_per_sweep=rate, max_sweeps=solver.max_sweeps if capped else "",
               peak_mib=round(peak / 2**20, 1), total_s=round(wall, 2), aborted=aborted)
    for part, res, stages in (("value", sol.value if sol else None, value_stages),
                              ("time", sol.time if sol else None, time_stages)):
        fine = stages[-1] if stages else None
        coarse = stages[:-1]
        row[f"{part}_coarse_sweeps"] = sum(s["sweeps"] for s in coarse)
        row[f"{part}_coarse_s"] = round(sum(s["seconds"] for s in coarse), 2)
        if res is not None:
            st = res.stats
            row[f"{part}_sweeps"] = st.sweeps
            row[f"{part}_work"] = st.work or st.sweeps
            row[f"{part}_s"] = round(st.seconds, 2)
            row[f"{part}_converged"] = st.converged
            row[f"{part}_err_est"] = st.error_estimate
            row[f"{part}_residual"] = st.residual
            row[f"{part}_s_per_sweep"] = st.seconds / max(st.sweeps, 1)
            row[f"{part}_label"] = st.method
            tol = st.tolerance
        else:  # aborted by the watchdog
            row[f"{part}_sweeps"] = fine["sweeps"] if fine else 0
            row[f"{part}_s"] = round(fine["seconds"], 2) if fine else 0.0
            row[f"{part}_converged"] = False
            row[f"{part}_residual"] = fine["residual"] if fine else math.inf
            row[f"{part}_s_per_sweep"] = fine["seconds"] / max(fine["sweeps"], 1) if fine else math.nan
            tol = solver.tol
        if not row[f"{part}_converged"] and fine is not None:
            row[f"{part}_extrap_more_sweeps"] = extrapolate_sweeps(fine["history"], tol)
    return row, sol


def max_diff(a, b) -> float:
    if a is None or b is None:
        return math.nan
    with np.errstate(invalid="ignore"):
        return float(np.nanmax(np.abs(np.asarray(a, float) - np.asarray(b, float))))


# ---------------------------------------------------------------- the peer: pymdptoolbox

def peer_inspection(cfg, grid, chain, V_engine, tol: float, limit: float, chunk: int = 200) -> dict:
    """pymdptoolbox ValueIteration on the chain's MDP: P[u] (N x N CSR), R[s, u] = -(dt c + sum of
    p * terminal value over terminal targets), terminal cells absorbing (P = 1 to themselves,
    R = 0), discount 1, epsilon = ``tol``; run in chunks of ``chunk`` iterations until it stops
    or ``limit`` seconds have passed."""
    import scipy.sparse as sp

    import mdptoolbox.mdp as mdp
    import mdptoolbox.util as mutil

    # the input check builds dense S x S arrays (2 TB here): bypass it, in this process only
    mutil.check = lambda *a, **k: None
    mdp._util.check = mutil.check
    n = grid.size
    term = chain.terminal.ravel()
    tv = chain.terminal_value.ravel()
    cost = chain.cost  # (K, U, B): the inspection chain has one block and cost 1 everywhere
    if not np.all(cost == cost.flat[0]):
        raise ValueError("peer MDP: expected a constant running cost")
    c = float(cost.flat[0])
    t_build = time.perf_counter()
    P, R = [], np.zeros((n, len(chain.controls)))
    idx = np.arange(n)
    for u in range(len(chain.controls)):
        targets, probs, dt = chain_law(chain, np.full(n, u))
        if np.any(targets[~term] < 0):
            raise ValueError("peer MDP: absorbing ends not handled")
        t = np.where(term[:, None], idx[:, None], targets)
        p = np.where(term[:, None], 0.0, probs)
        p[term, 0] = 1.0  # terminal: absorbing with probability 1
        into = term[t] & ~term[:, None]
        R[:, u] = np.where(term, 0.0, -(np.where(term, 0.0, dt) * c + (p * np.where(into, tv[t], 0.0)).sum(axis=1)))
        rows = np.repeat(idx, t.shape[1])
        P.append(sp.csr_matrix((p.ravel(), (rows, t.ravel())), shape=(n, n)))  # duplicates summed
    build_s = time.perf_counter() - t_build
    rowsum = max(float(np.max(np.abs(np.asarray(Pu.sum(axis=1)).ravel() - 1))) for Pu in P)

    def span_of(V):  # span of one more Bellman step's change (untimed)
        Q = np.max([R[:, u] + P[u].dot(V) for u in range(len(P))], axis=0)
        d = Q - V
        return float(d.max() - d.min())

    V = np.zeros(n)
    iters, spans, seconds = 0, [], 0.0
    stopped = False
    while True:
        with contextlib.redirect_stdout(io.StringIO()):  # its discount-1 warning, once per chunk
            vi = mdp.ValueIteration(P, R, 1.0, epsilon=tol, max_iter=chunk)
        vi.V = V.copy()  # continue from the last chunk (its constructor starts at 0)
        t0 = time.perf_counter()
        vi.run()
        seconds += time.perf_counter() - t0
        V = np.asarray(vi.V)
        iters += vi.iter
        spans.append((iters, span_of(V)))
        if vi.iter < chunk:
            stopped = True  # its own stop: span(V_k - V_{k-1}) < epsilon
            break
        if seconds > limit:
            break
    last_span = spans[-1][1]
    more = math.nan
    if not stopped and len(spans) >= 3:
        (i1, s1), (i2, s2) = spans[-2], spans[-1]
        rho = (s2 / s1) ** (1.0 / (i2 - i1)) if s1 > 0 and s2 > 0 else math.nan
        more = math.log(tol / s2) / math.log(rho) if 0 < rho < 1 else math.inf
    Vpeer = -V.reshape(grid.shape)
    free = ~chain.terminal
    diff = float(np.max(np.abs(Vpeer[free] - V_engine[free])))
    return dict(iterations=iters, seconds=seconds, build_s=build_s, converged=stopped, span=last_span,
                diff=diff, rowsum_err=rowsum, rate=seconds / max(iters, 1), more=more)


# ---------------------------------------------------------------- output

COLUMNS = ["case", "grid", "cells", "method", "engine", "tol", "time_tol",
           "value_sweeps", "value_work", "value_coarse_sweeps", "value_s", "value_coarse_s", "value_converged",
           "value_err_est", "value_residual", "value_s_per_sweep", "value_extrap_more_sweeps", "value_label",
           "time_sweeps", "time_work", "time_coarse_sweeps", "time_s", "time_coarse_s", "time_converged",
           "time_err_est", "time_residual", "time_s_per_sweep", "time_extrap_more_sweeps", "time_label",
           "total_s", "peak_mib", "maxrss_mib", "probe_s_per_sweep", "max_sweeps", "aborted",
           "dV_vs_baseline", "dT_vs_baseline", "policy_cells_vs_baseline", "dV_vs_line", "dT_vs_line",
           "policy_cells_vs_line", "speedup_vs_baseline", "notes"]


def fmt_solve(row: dict, part: str) -> str:
    sw, s, conv = row.get(f"{part}_sweeps"), row.get(f"{part}_s"), row.get(f"{part}_converged")
    err = row.get(f"{part}_err_est", math.nan)
    res = row.get(f"{part}_residual", math.nan)
    co = row.get(f"{part}_coarse_sweeps", 0)
    text = f"{sw:>7}{'+' + str(co) if co else '':<7} {s:>8.1f}s"
    if conv:
        text += f"  ok   err~{err:8.1e} dV {res:8.1e}"
    else:
        more = row.get(f"{part}_extrap_more_sweeps", math.nan)
        rate = row.get(f"{part}_s_per_sweep", math.nan)
        text += f"  NOT converged after {sw} sweeps / {s:.0f} s (max|dV| {res:.1e}, err~{err:.1e}"
        if math.isfinite(more):
            text += f"; extrapolated: ~{more:,.0f} more sweeps ~ {more * rate:,.0f} s more"
        elif more == math.inf:
            text += "; not contracting"
        text += ")"
    return text


def print_row(row: dict) -> None:
    print(f"  {row['method']:<10} value {fmt_solve(row, 'value')}", flush=True)
    print(f"  {'':<10} time  {fmt_solve(row, 'time')}", flush=True)
    peak = "not measured" if math.isnan(row["peak_mib"]) else f"{row['peak_mib']} MiB (tracemalloc)"
    extra = f"  {'':<10} total {row['total_s']:.1f} s, peak {peak}"
    if row["method"] != "baseline" and isinstance(row.get("dV_vs_baseline"), float):
        extra += (f", max|dV - baseline| {row['dV_vs_baseline']:.2e}, max|dT - baseline| "
                  f"{row['dT_vs_baseline']:.2e}, policy differs in {row.get('policy_cells_vs_baseline', '?')} cells")
        if row.get("speedup_vs_baseline"):
            extra += f", speed-up {row['speedup_vs_baseline']}"
    print(extra, flush=True)
    if row.get("notes"):
        print(f"  {'':<10} NOTE: {row['notes']}", flush=True)
    if row.get("aborted"):
        print(f"  {'':<10} ABORTED by the watchdog: {row['aborted']}", flush=True)


def check_agreement(row: dict, ref: dict, ref_name: str) -> list[str]:
    """Notes where the difference to ``ref`` exceeds both error estimates plus the tolerances."""
    notes = []
    for part, key in (("value", "dV"), ("time", "dT")):
        d = row.get(f"{key}_vs_{ref_name}")
        if not isinstance(d, float) or not math.isfinite(d):
            continue
        ea, eb = row.get(f"{part}_err_est", math.inf), ref.get(f"{part}_err_est", math.inf)
        bound = (ea if math.isfinite(ea) else 0) + (eb if math.isfinite(eb) else 0)
        both = row.get(f"{part}_converged") and ref.get(f"{part}_converged")
        if both and d > bound + 2 * row["tol"]:
            notes.append(f"{part}: max|diff vs {ref_name}| {d:.2e} > sum of error estimates {bound:.2e} + 2 tol")
        if both and d > 10 * max(ea, row["tol"]):
            notes.append(f"{part}: diff vs {ref_name} {d:.2e} is > 10x this method's estimate {ea:.2e}")
    return notes


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=",".join(CASES), help=f"comma list of: {', '.join(CASES)}")
    ap.add_argument("--methods", default="baseline,line,policy-sweeps",
                    help="comma list of: " + ", ".join(METHODS))
    ap.add_argument("--baseline-limit", type=float, default=300.0,
                    help="wall-clock seconds per baseline solve (value, time) and for the peer")
    ap.add_argument("--limit", type=float, default=300.0, help="wall-clock seconds per solve of the other methods")
    ap.add_argument("--threads", type=int, default=None, help="numba threads (default: NUMBA_NUM_THREADS)")
    ap.add_argument("--quick", action="store_true", help="small grids: check that everything runs")
    ap.add_argument("--no-peer", action="store_true", help="skip pymdptoolbox")
    ap.add_argument("--no-memory", action="store_true",
                    help="skip the second, traced run of each solve that measures its peak memory")
    ap.add_argument("--out", default=str(ROOT / "results/bench_solver.csv"))
    args = ap.parse_args()
    import numba

    if args.threads:
        numba.set_num_threads(args.threads)
    cases = [c.strip() for c in args.cases.split(",") if c.strip()]
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    for c in cases:
        if c not in CASES:
            ap.error(f"unknown case {c!r}; expected some of {', '.join(CASES)}")
    for m in methods:
        if m not in METHODS:
            ap.error(f"unknown method {m!r}; expected some of {', '.join(METHODS)}")
    out = Path(args.out)
    print(f"bench/solver.py  {time.strftime('%Y-%m-%d %H:%M:%S UTC', time.gmtime())}  threads: "
          f"{numba.get_num_threads()} (NUMBA_NUM_THREADS={os.environ.get('NUMBA_NUM_THREADS', 'unset')}), "
          f"cpus {os.cpu_count()}, load {os.getloadavg()[0]:.2f}")
    print(f"methods: {', '.join(f'{m} = {METHODS[m]}' for m in methods)}; limits per solve: baseline "
          f"{args.baseline_limit:g} s, others {args.limit:g} s{'; QUICK grids' if args.quick else ''}")
    print("columns: sweeps on the fine grid (+ sweeps on the coarse levels before it), seconds of the fine "
          "solve, converged, the solver's error estimate (err~) and its last max|dV|; total = the whole "
          "solve_min_time call, untraced; peak = tracemalloc peak of a second run of the same solve\n", flush=True)
    rows: list[dict] = []
    for name in cases:
        path, sets, quick, tiny, chain_fn, grid_fn, *rest = CASES[name]
        mirror_fn = rest[0] if rest else (lambda cfg, g: None)
        cfg, _ = config.load(ROOT / path, sets + (quick if args.quick else []))
        grid = grid_fn(cfg)
        built: dict = {}

        def chain_for(g, cfg=cfg, chain_fn=chain_fn, built=built):
            # solve_min_time and the probe ask for the fine chain more than once: build it once
            if g not in built:
                if len(built) > 4:
                    built.clear()
                built[g] = chain_fn(cfg, g)
            return built[g]

        # warm numba (compile or load the cache) for this case's kernels and every method
        tcfg, _ = config.load(ROOT / path, sets + tiny)
        tgrid = grid_fn(tcfg)
        for m in methods:
            s = dataclasses.replace(tcfg.solver, **METHODS[m], max_sweeps=400)
            solve_min_time(lambda g: chain_fn(tcfg, g), tgrid, s, tcfg.model.penalty, Watch(1e9, "warm", 1e9),
                           mirror=mirror_fn(tcfg, tgrid))
            probe_rate(chain_fn(tcfg, tgrid), s, 2)
        print(f"== {name}: {path} {' '.join(sets + (quick if args.quick else []))}  grid "
              f"{'x'.join(map(str, grid.shape))} ({grid.size:,} cells), tol {cfg.solver.tol:g}, "
              f"coarse_levels {cfg.solver.coarse_levels}, extrapolate {cfg.solver.extrapolate}", flush=True)
        sols: dict = {}
        case_rows: dict = {}
        for m in methods:
            limit = args.baseline_limit if m == "baseline" else args.limit
            row, sol = run_case(name, cfg, chain_for, grid, m, limit, mirror_fn(cfg, grid), not args.no_memory)
            row["maxrss_mib"] = round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1)
            sols[m] = sol
            case_rows[m] = row
            notes = []
            for ref in ("baseline", "line"):
                if ref in sols and ref != m:
                    a, b = sol, sols[ref]
                    row[f"dV_vs_{ref}"] = max_diff(a.value.V if a else None, b.value.V if b else None)
                    row[f"dT_vs_{ref}"] = max_diff(a.time.V if a else None, b.time.V if b else None)
                    if a is not None and b is not None:
                        row[f"policy_cells_vs_{ref}"] = int(np.count_nonzero(a.value.policy != b.value.policy))
                    notes += check_agreement(row, case_rows[ref], ref)
            if m != "baseline" and "baseline" in case_rows:
                b = case_rows["baseline"]
                both = b["value_converged"] and b["time_converged"]
                sp_ = b["total_s"] / row["total_s"] if row["total_s"] > 0 else math.nan
                row["speedup_vs_baseline"] = f"{'' if both else '>= '}{sp_:.1f}x"
            row["notes"] = "; ".join(notes)
            rows.append(row)
            print_row(row)
            write_csv(rows, out, COLUMNS)
        if name == "inspection" and not args.no_peer:
            ref = "line" if sols.get("line") is not None else next((m for m in methods if sols.get(m)), None)
            if ref is None:
                continue
            try:
                chain = chain_for(grid)
                tol = cfg.solver.tol
                tracemalloc.start()
                tracemalloc.reset_peak()
                pr = peer_inspection(cfg, grid, chain, sols[ref].value.V, tol, args.baseline_limit)
                peak = tracemalloc.get_traced_memory()[1]
                tracemalloc.stop()
            except Exception as exc:  # report, keep the engine's rows
                tracemalloc.stop()
                print(f"  peer       pymdptoolbox failed: {exc!r}", flush=True)
                continue
            ref_row = case_rows[ref]
            ref_value_s = ref_row["value_s"] + ref_row["value_coarse_s"]
            ratio = pr["seconds"] / ref_value_s if ref_value_s > 0 else math.nan
            done = pr["converged"]
            more = "" if done or not math.isfinite(pr["more"]) else (
                f" (extrapolated: ~{pr['more']:,.0f} more iterations ~ {pr['more'] * pr['rate']:,.0f} s more)")
            text = (f"  {'peer':<10} pymdptoolbox ValueIteration (discount 1, epsilon {tol:g} on span(dV), V0 = 0): "
                    f"{pr['iterations']} iterations {pr['seconds']:.1f} s ({pr['rate'] * 1e3:.1f} ms/iteration; "
                    f"matrices built in {pr['build_s']:.1f} s, untimed), "
                    f"{'stopped by its epsilon' if done else 'NOT converged (wall-clock limit)'}, last span(dV) "
                    f"{pr['span']:.2e}{more}; max|V_peer - V_{ref}| over free cells {pr['diff']:.2e}; time / "
                    f"{ref}'s value solve ({ref_value_s:.1f} s incl. coarse levels) = {'' if done else '>= '}{ratio:.0f}x; "
                    f"peak {peak / 2**20:.0f} MiB (tracemalloc)")
            print(text, flush=True)
            rows.append(dict(case=name, grid="x".join(map(str, grid.shape)), cells=grid.size,
                             method="peer pymdptoolbox", engine="mdptoolbox.mdp.ValueIteration (Jacobi, sparse)",
                             tol=tol, value_sweeps=pr["iterations"], value_s=round(pr["seconds"], 2),
                             value_converged=done, value_residual=pr["span"], value_s_per_sweep=pr["rate"],
                             value_extrap_more_sweeps=pr["more"],
                             value_label="span(V_k - V_k-1), discount 1, V0 = 0", total_s=round(pr["seconds"], 2),
                             peak_mib=round(peak / 2**20, 1),
                             maxrss_mib=round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, 1),
                             **{f"dV_vs_{ref}": pr["diff"]},
                             notes=f"time / {ref} value solve = {'>= ' if not done else ''}{ratio:.1f}x; "
                                   f"P row sums off by {pr['rowsum_err']:.1e}; diff over free cells only"))
            write_csv(rows, out, COLUMNS)
        sols.clear()
        built.clear()
        print(flush=True)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
