"""Obstacle culling benchmark: controller decisions per second with a k-d tree, a vectorised scan
and no culling (every obstacle's table term evaluated, the far ones set to their far-field value),
and whole study runs per second, in this one process. Prints and writes results/bench_obstacles.csv.

Decisions are timed on random worlds of the study (UAV at the centre, N obstacles uniform); beyond
N = 400 the area grows to keep the study's largest density (1 per m^2), so the number in range
stays ~13 while N grows. Runs (the study's, with the reference) only for N <= 400.

Usage: .venv/bin/python bench/obstacles.py [--decisions 2000] [--runs 20] [--counts 100 200 400 4000 40000]
Needs the chapter 8 tables (make tables/ch8_waypoint_wind.h5 tables/ch8_obstacle_safe.h5).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from results import write_csv  # bench/results.py (the script's folder is on sys.path)
ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    from dubins_nav import config, sim
    from dubins_nav.sim import montecarlo, obstacles as ob
    from dubins_nav.sim.obstacles import loop, world

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=str(ROOT / "configs/ch8_study.yaml"))
    ap.add_argument("--decisions", type=int, default=2000)
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--counts", type=int, nargs="+", default=[100, 200, 400, 4000, 40000])
    ap.add_argument("--out", default=str(ROOT / "results/bench_obstacles.csv"))
    a = ap.parse_args()
    rows = []
    for n in a.counts:
        half = 10.0 * max(1.0, (n / 400) ** 0.5)
        area = [f"random.area.x=[{-half}, {half}]", f"random.area.y=[{-half}, {half}]"]
        cfg, _ = config.load_as(a.config, [f"random.count={n}"] + area, "scenario", sim.registry(), "obstacles")
        s = world.setup(cfg)
        rng = np.random.default_rng(0)
        worlds = [world.initial_world(cfg, s, rng) for _ in range(50)]
        base = {}
        for method in ("none", "kdtree", "scan"):
            loop.decide(cfg, s, *worlds[0], "composed", 0.3, method)  # warm up
            t0 = time.perf_counter()
            us = []
            for k in range(a.decisions):
                X, W, O = worlds[k % len(worlds)]
                us.append(loop.decide(cfg, s, X, W, O, "composed", 0.3, method).u)
            sec = time.perf_counter() - t0
            base[method] = us
            rows.append({"what": "decision", "N": n, "area_m": 2 * half, "method": method, "count": a.decisions,
                         "seconds": sec, "per_second": a.decisions / sec})
        assert base["none"] == base["kdtree"] == base["scan"], "culling changed a decision"
        if n > 400:
            continue
        for method in ("none", "kdtree", "scan"):
            cfgm, _ = config.load_as(a.config, [f"random.count={n}", f"culling={method}"], "scenario",
                                     sim.registry(), "obstacles")
            t0 = time.perf_counter()
            out = montecarlo.run_many(ob.run_one, cfgm, a.runs, seed=1, workers=1)
            sec = time.perf_counter() - t0
            steps = sum(r["steps"] + r.get("reference_steps", 0) for r in out)
            rows.append({"what": "run", "N": n, "area_m": 2 * half, "method": method, "count": a.runs, "seconds": sec,
                         "per_second": a.runs / sec, "steps": steps, "us_per_step": 1e6 * sec / steps})
    for r in rows:
        if r["method"] != "none":
            ref = next(q for q in rows if q["what"] == r["what"] and q["N"] == r["N"] and q["method"] == "none")
            r["speedup_vs_none"] = r["per_second"] / ref["per_second"]
    print(f"{'what':9} {'N':>6} {'method':7} {'per s':>9} {'speed-up':>8}")
    for r in rows:
        print(f"{r['what']:9} {r['N']:6d} {r['method']:7} {r['per_second']:9.1f} {r.get('speedup_vs_none', 1.0):8.2f}")
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    cols = ["what", "N", "area_m", "method", "count", "seconds", "per_second", "steps", "us_per_step", "speedup_vs_none"]
    write_csv(rows, out, cols)  # bench/results.py: + date, commit, machine
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
