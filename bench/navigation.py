"""Decision latency of the chapter 11 controllers with 50 obstacles: the compiled searches
(control.search) against the plain-Python reference (control.navigation.reference_decide), in this
one process, at n_max = 3 / 3 actions (the text's study) and n_max = 5 / 5 actions (its full search).
Prints and writes results/bench_navigation.csv. Then the help of ``search.on_failure: planner``:
one call of the compiled planner (control.planner.shortest_path_corner, A*) against its naive
reference (naive_corner: shapely and scipy's Dijkstra) on random worlds of 12, 24 and 50 obstacles,
their lengths compared, to results/bench_planner.csv.

Scenes are random (UAV at the origin, waypoint 1.5 m ahead, N obstacles uniform in the 3.5 m square
of configs/ch11_study.yaml); "failing" scenes are those whose search fails, so the whole tree
(.7) is evaluated: the worst case. Each latency is the median over the scenes (ms).

Usage: .venv/bin/python bench/navigation.py [--table tables/ch11_navigation.h5] [--scenes 40]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from results import write_csv  # bench/results.py (the script's folder is on sys.path)
ROOT = Path(__file__).resolve().parents[1]


def _scenes(rng, n, count):
    out = []
    for _ in range(count):
        O = np.column_stack([rng.uniform(-1.0, 2.5, n), rng.uniform(-1.75, 1.75, n)])
        O = O[np.hypot(O[:, 0], O[:, 1]) > 0.15]
        ro, po = np.hypot(O[:, 0], O[:, 1]), np.arctan2(O[:, 1], O[:, 0])
        out.append((1.5, float(rng.uniform(-0.3, 0.3)), ro, po))
    return out


def _time(fn, scenes, repeat):
    per = []
    for sc in scenes:
        t0 = time.perf_counter()
        for _ in range(repeat):
            d = fn(*sc)
        per.append((time.perf_counter() - t0) / repeat)
    return float(np.median(per)) * 1e3, d


def main() -> None:
    from dubins_nav.control import navigation as nav

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--table", default=str(ROOT / "tables/ch11_navigation.h5"))
    ap.add_argument("--scenes", type=int, default=40)
    ap.add_argument("--obstacles", type=int, default=50)
    ap.add_argument("--out", default=str(ROOT / "results/bench_navigation.csv"))
    a = ap.parse_args()
    t = nav.load_navigation_table(a.table, hazard=True)
    rng = np.random.default_rng(0)
    rows = []
    for p, n_max in ((3, 3), (5, 5)):
        acts = np.linspace(-t.u_max, t.u_max, p)
        pool = _scenes(rng, a.obstacles, 20 * a.scenes)
        failing = [sc for sc in pool if nav.decide(t, "bfs", *sc, acts, 0.1, n_max).failed][:a.scenes]
        for kind, scenes in (("random", pool[:a.scenes]), ("failing", failing)):
            if not scenes:
                continue
            for c in ("bfs", "bfsc", "dfs"):
                fast = lambda rw, pw, ro, po: nav.decide(t, c, rw, pw, ro, po, acts, 0.1, n_max)  # noqa: E731
                slow = lambda rw, pw, ro, po: nav.reference_decide(t, c, rw, pw, ro, po, acts, 0.1, n_max)  # noqa: E731
                fast(*scenes[0])  # compile / warm up
                ms_fast, d = _time(fast, scenes, 20)
                ref_scenes = scenes[:max(3, a.scenes // (10 if n_max == 3 else 40))]
                ms_slow, _ = _time(slow, ref_scenes, 1)
                ms_fast_same, _ = _time(fast, ref_scenes, 20)
                nodes = int(np.median([nav.decide(t, c, *sc, acts, 0.1, n_max).nodes for sc in scenes]))
                rows.append({"controller": c, "actions": p, "n_max": n_max, "scenes": kind, "count": len(scenes),
                             "obstacles": a.obstacles, "median_nodes": nodes, "compiled_ms": ms_fast,
                             "reference_ms": ms_slow, "speedup": ms_slow / ms_fast_same,
                             "tree_nodes_7": nav.tree_nodes(p, n_max)})
                r = rows[-1]
                print(f"{c:5s} {p} actions n_max {n_max} {kind:7s} ({len(scenes)} scenes, median {nodes} nodes): "
                      f"compiled {ms_fast:.3f} ms, reference {ms_slow:.1f} ms, x{r['speedup']:.0f}")
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_csv(rows, out)  # bench/results.py: + date, commit, machine
    print(f"wrote {out} (table {a.table}, grid {'x'.join(map(str, t.grid.shape))})")
    _planner(rng, a.scenes, out.parent / "bench_planner.csv")


def _planner(rng, count: int, out: Path) -> None:
    """The planner's latency (median ms a call) and its agreement with the naive graph."""
    from dubins_nav.control import planner

    rows = []
    for n in (12, 24, 50):
        worlds = [np.column_stack([rng.uniform(-1.75, 1.75, n), rng.uniform(-1.75, 1.75, n)]) for _ in range(count)]
        call = lambda O: planner.shortest_path_corner(-1.5, 0.0, 0.0, 0.0, O[:, 0].copy(), O[:, 1].copy(), 0.2)  # noqa: E731
        call(worlds[0])  # compile / warm up
        fast, slow, gap = [], [], 0.0
        for k, O in enumerate(worlds):
            t0 = time.perf_counter()
            for _ in range(20):
                x = call(O)
            fast.append((time.perf_counter() - t0) / 20)
            if k < 3:
                t0 = time.perf_counter()
                y = planner.naive_corner(-1.5, 0.0, 0.0, 0.0, O[:, 0], O[:, 1], 0.2)
                slow.append(time.perf_counter() - t0)
                if x[3] and y[3]:
                    gap = max(gap, abs(x[2] - y[2]) / y[2])
        rows.append({"obstacles": n, "worlds": count, "compiled_ms": float(np.median(fast)) * 1e3,
                     "compiled_max_ms": float(np.max(fast)) * 1e3, "naive_ms": float(np.median(slow)) * 1e3,
                     "length_rel_gap": gap})
        r = rows[-1]
        print(f"planner, {n} obstacles ({count} worlds): compiled {r['compiled_ms']:.3f} ms median, "
              f"{r['compiled_max_ms']:.2f} ms at most; naive {r['naive_ms']:.0f} ms; lengths within {gap:.1e}")
    write_csv(rows, out)  # bench/results.py: + date, commit, machine
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
