"""Simulation benchmark: look-ahead decisions per second and Monte Carlo runs per second.

All in this one process (and its workers), against straightforward baselines:
- decisions: the compiled look-ahead (control/compiled.py) and the numpy reference
  (control/lookahead.py) against a plain Python loop over candidates and reds (math module),
  for 4 and 100 reds, 11 candidates (section 7.5); all three must pick the same control;
- Monte Carlo: the intercept scenario (4 reds) as run by ``simulate`` (compiled loop, local
  processes) against a straightforward Python step loop (numpy look-ahead and kinematics, one
  process); the first runs of both must end alike;
- runs per second of every registered scenario on its shipped study config (``STUDIES``: the
  Makefile's study targets), ``--study-runs`` runs on ``--workers`` processes through
  ``montecarlo.run_many`` (as ``simulate --runs``): wall-clock runs/s, and CPU seconds (this
  process and its workers) per run; a scenario whose table is missing is reported as skipped.
Writes results/bench_simulation.csv (bench/results.py write_csv).

    python bench/simulation.py [--table tables/ch7_tailchase.h5] [--runs 200] [--study-runs 200]
        [--scenarios duel,inspection]
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import sys
import time
from pathlib import Path

import numpy as np

from results import write_csv  # bench/results.py (the script's folder is on sys.path)
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from dubins_nav import config, sim  # noqa: E402
from dubins_nav.control.lookahead import lookahead_control  # noqa: E402
from dubins_nav.control.roles import load_role_table  # noqa: E402
from dubins_nav.control import compiled
from dubins_nav.sim import intercept  # noqa: E402
from dubins_nav.sim.engine import draw_relative_starts, streams  # noqa: E402
from dubins_nav.kinematics import arc_step, relative_state, wrap  # noqa: E402
from dubins_nav.sim.montecarlo import run_many, run_one, run_seeds  # noqa: E402

# scenario -> (config, --set overrides): the Makefile's study of each (duel-mc, intercept-mc, fig-9.9,
# fig-8.5 at N = 400, fig-10.7, fig-11.6 on the small chapter 11 table when the full one is absent)
STUDIES = {
    "duel": ("configs/ch4_duel_mc.yaml", ["blue_avoids=true"]),
    "intercept": ("configs/ch7_intercept_mc.yaml", []),
    "inspection": ("configs/ch9_team_3v3.yaml", []),
    "obstacles": ("configs/ch8_study.yaml", ["random.count=400"]),
    "urban": ("configs/ch10_fig10.7.yaml", []),
    "navigation": ("configs/ch11_study.yaml", ["obstacle_sigma=0.039"]),
}


def _cpu() -> float:
    """User + system seconds of this process and of its finished workers."""
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def bench_scenarios(names: list[str], runs: int, workers: int) -> list[dict]:
    """Runs per second of each scenario's study (one warm run first: compile or load the caches)."""
    rows = []
    for name in names:
        path, sets = STUDIES[name]
        if name == "navigation" and not (ROOT / "tables/ch11_navigation.h5").exists():
            sets = sets + ["table=tables/ch11_navigation_small.h5"]
        measure = f"{name} study runs/s ({Path(path).name}{', ' + ' '.join(sets) if sets else ''})"
        try:
            cfg, _ = config.load_as(ROOT / path, sets, "scenario", sim.registry(), name)
            cwd = os.getcwd()
            os.chdir(ROOT)  # the configs name their tables relative to the checkout
            try:
                sim.scenario(name).prepare(cfg)
                run_one(cfg, 0, run_seeds(1, 1)[0])
                c0, t0 = _cpu(), time.perf_counter()
                run_many(run_one, cfg, runs, seed=1, workers=workers)
                wall, cpu = time.perf_counter() - t0, _cpu() - c0
            finally:
                os.chdir(cwd)
        except Exception as exc:  # a missing table: say so, bench the others
            rows.append({"measure": measure, "method": "skipped", "value": float("nan"), "ratio_vs_baseline": "",
                         "note": f"{type(exc).__name__}: {exc}"[:200]})
            continue
        rows.append({"measure": measure, "method": f"simulate, {workers} processes", "value": runs / wall,
                     "ratio_vs_baseline": "",
                     "note": f"{runs} runs in {wall:.1f} s wall incl. worker start; {cpu / runs * 1e3:.1f} CPU-ms/run "
                             f"({2 * runs / cpu:.1f} runs/s on 2 idle cores)"})
    return rows

CAND = [round(-0.5 + 0.1 * k, 10) for k in range(11)]


def python_lookahead(tbl, rels, cand, T, H):
    """(7.48) by plain loops: per candidate, per red, the chain's six moves at the nearest cell
    (T, H: the tables as flat Python lists)."""
    g = tbl.grid
    (ar, ap, aa), (n_r, n_p, n_a) = g.axes, g.shape
    m = tbl.role.model
    best, kbest = math.inf, 0
    for ku, u in enumerate(cand):
        tmin, hsum = math.inf, 0.0
        for r, phi, alpha in rels:
            i = min(max(int(round((r - ar.lo) / ar.step)), 0), n_r - 1)
            j = int(round((phi - ap.lo) / ap.step)) % n_p
            k = int(round((alpha - aa.lo) / aa.step)) % n_a
            rc, pc, ac = ar.lo + i * ar.step, ap.lo + j * ap.step, aa.lo + k * aa.step
            b = [m.v_other * math.cos(pc - ac) - m.v_self * math.cos(pc),
                 (m.v_self * math.sin(pc) - m.v_other * math.sin(pc - ac)) / rc - u, -u]
            h = [ar.step, ap.step, aa.step]
            dif = [0.0, 0.0, m.var / (2 * aa.step ** 2)]
            lam = []
            for a in range(3):
                lam += [max(-b[a], 0) / h[a] + dif[a], max(b[a], 0) / h[a] + dif[a]]
            cell = lambda ii, jj, kk: (ii * n_p + jj % n_p) * n_a + kk % n_a  # noqa: E731
            tg = [cell(i if i == 0 else i - 1, j, k), cell(i if i == n_r - 1 else i + 1, j, k),
                  cell(i, j - 1, k), cell(i, j + 1, k), cell(i, j, k - 1), cell(i, j, k + 1)]
            q = sum(lam)
            t = (1.0 + sum(lam[x] * T[tg[x]] for x in range(6))) / q
            t += max(r - ar.hi, 0.0) / (m.v_self - m.v_other)
            tmin = min(tmin, t)
            hsum += sum(lam[x] * H[tg[x]] for x in range(6)) / q
        if tmin + hsum < best:
            best, kbest = tmin + hsum, ku
    return kbest


def bench_decisions(tbl, n_reds, n_states=200, seed=0):
    rng = np.random.default_rng(seed)
    states = [np.stack([rng.uniform(0.1, 2.5, n_reds), rng.uniform(-np.pi, np.pi, n_reds),
                        rng.uniform(-np.pi, np.pi, n_reds)], 1) for _ in range(n_states)]
    cand = np.array(CAND)
    tab = compiled.pack(tbl)
    compiled.lookahead(tab, states[0], cand, False)  # compile (or load the cache) outside the timing
    out, picks = {}, {}
    T, H = tbl.time.ravel().tolist(), tbl.hazard.ravel().tolist()
    for name, fn in (("python loop (baseline)", lambda s: python_lookahead(tbl, s.tolist(), CAND, T, H)),
                     ("numpy reference", lambda s: lookahead_control(tbl, s, cand).index),
                     ("compiled (simulate)", lambda s: compiled.lookahead(tab, s, cand, False))):
        reps = 1 if name.startswith("python") and n_reds > 10 else 3
        t0 = time.perf_counter()
        for _ in range(reps):
            picks[name] = [fn(s) for s in states]
        out[name] = reps * n_states / (time.perf_counter() - t0)
    agree = len({tuple(p) for p in picks.values()}) == 1
    return out, agree


def python_intercept(cfg, tbl, seed):
    """The intercept scenario as a plain step loop over numpy calls (the same seed use as
    sim/intercept.py, so the runs must end alike)."""
    start_rng, noise_rng = streams(seed, 2)
    B = np.array([cfg.blue.x, cfg.blue.y, cfg.blue.heading])
    R = draw_relative_starts(start_rng, cfg.random_start, B, [tbl.role.sector])
    dt, steps = cfg.timing.sample_time, int(round(cfg.timing.max_time / cfg.timing.sample_time))
    noise = tbl.role.model.sigma_other * np.sqrt(dt) * noise_rng.standard_normal((steps, len(R)))
    s = tbl.role.sector
    for k in range(steps + 1):
        rel = relative_state(B[None], R)
        cells = tbl.grid.nearest(rel)  # the table's sets, as sim/intercept.py's default sets: table
        if (tbl.grid.axes[0].coords()[cells[0]] <= s.collision + 1e-9).any():
            return "collision", k * dt
        if tbl.target[cells].any():
            return "intercept", k * dt
        if k == steps:
            return "timeout", k * dt
        u = lookahead_control(tbl, rel, np.array(CAND)).u
        B = np.array(arc_step(*B, tbl.role.model.v_self, u, dt))
        x, y, th = arc_step(R[:, 0], R[:, 1], R[:, 2], tbl.role.model.v_other, 0.0, dt)
        R = np.stack([x, y, wrap(th + noise[k])], axis=1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--table", default=str(ROOT / "tables/ch7_tailchase.h5"))
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--baseline-runs", type=int, default=10)
    ap.add_argument("--workers", type=int, default=os.cpu_count())
    ap.add_argument("--study-runs", type=int, default=200, help="runs of each scenario's study")
    ap.add_argument("--scenarios", default=",".join(STUDIES), help="comma-separated scenarios to bench")
    ap.add_argument("--out", default=str(ROOT / "results/bench_simulation.csv"))
    args = ap.parse_args()
    tbl = load_role_table(args.table, "blue")
    rows = []
    for n in (4, 100):
        rate, agree = bench_decisions(tbl, n)
        base = rate["python loop (baseline)"]
        for name, r in rate.items():
            rows.append({"measure": f"look-ahead decisions/s, {n} reds, 11 candidates", "method": name,
                         "value": r, "ratio_vs_baseline": r / base, "note": f"same picks: {agree}"})

    cfg, _ = config.load_as(ROOT / "configs/ch7_intercept_mc.yaml", [f"table={args.table}"], "scenario",
                            {"intercept": intercept.InterceptConfig}, "intercept")
    seeds = run_seeds(1, args.runs)
    intercept.run(cfg, seeds[0])  # compile / load the cache
    t0 = time.perf_counter()
    base_rows = [python_intercept(cfg, tbl, s) for s in seeds[:args.baseline_runs]]
    base_rate = args.baseline_runs / (time.perf_counter() - t0)
    one = run_many(intercept.run_one, cfg, args.baseline_runs, seed=1, workers=1)
    same = all(r["outcome"] == b[0] and abs(r["time"] - b[1]) < 1e-9 for r, b in zip(one, base_rows))
    t0 = time.perf_counter()
    run_many(intercept.run_one, cfg, args.runs, seed=1, workers=1)
    rate1 = args.runs / (time.perf_counter() - t0)
    t0 = time.perf_counter()
    run_many(intercept.run_one, cfg, args.runs, seed=1, workers=args.workers)
    rate_w = args.runs / (time.perf_counter() - t0)
    for name, r, note in (("python step loop, 1 process (baseline)", base_rate, f"{args.baseline_runs} runs"),
                          ("simulate, 1 process", rate1, f"{args.runs} runs; same outcomes as baseline: {same}"),
                          (f"simulate, {args.workers} processes", rate_w, f"{args.runs} runs, incl. worker start")):
        rows.append({"measure": "intercept Monte Carlo runs/s (4 reds, max 300 s, dt 0.05 s)", "method": name,
                     "value": r, "ratio_vs_baseline": r / base_rate, "note": note})
    rows += bench_scenarios([n for n in args.scenarios.split(",") if n], args.study_runs, args.workers)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_csv(rows, out)  # bench/results.py: + date, commit, machine
    for r in rows:
        ratio = f"{r['ratio_vs_baseline']:>9.1f}x" if r["ratio_vs_baseline"] != "" else " " * 10
        print(f"{r['measure']:<62} {r['method']:<40} {r['value']:>12.1f} {ratio}  {r['note']}")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
