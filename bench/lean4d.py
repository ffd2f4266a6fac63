"""The 4-D solve against its floor: a navigation solve's seconds in yardstick sweeps, and its peak
memory per grid cell.

The yardstick (``yardstick_sweep`` below) is the plainest Gauss-Seidel sweep of a chain of this
kind: two 2-D blocks with their rates per control precomputed, the cell's probabilities the block
rates over their sum, the last axis periodic, min over the controls, in place; no stopping test, no
policy store. No solver of the chain can sweep for less, so "the solve costs S yardstick sweeps" is
the solve's cost in units that do not depend on the machine or its load.

For each ``--points`` N (points per r axis; bearings every ``--angle`` degrees), in this one
command: the yardstick's best sweep on the N x A x N x A grid with the solve's number of controls
(one thread), then ``dubins-nav solve navigation configs/ch11_navigation.yaml`` on that grid in a
child process (``--threads 1``) whose peak RSS the kernel reports (wait4). Rows: cells, the solve's
summed ``solver_seconds`` (value and time) and wall seconds, the yardstick sweep, their ratio, peak
RSS; then the growth of peak RSS per cell between the two grids (what a larger grid costs: the
fixed cost of Python, numba and h5py cancels). With ``--baseline DIR`` the same solves by the code
checked out in DIR (with its own config, as it shipped), alternated with this code's on each
grid, and the yardstick timed around each (its quietest sweep taken). Writes
results/bench_lean4d.csv.

    .venv/bin/python bench/lean4d.py [--points 21,41] [--angle 10] [--controls -1,0,1] [--set KEY=VALUE ...]
        [--baseline DIR]     # DIR: e.g. git worktree add /tmp/base <commit>: the same solves by that code
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from numba import njit

from results import write_csv  # bench/results.py (the script's folder is on sys.path)

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs/ch11_navigation.yaml"


@njit(cache=True)
def yardstick_sweep(V, ra, rb, cost_dt):
    """One in-place Gauss-Seidel sweep of V (n1, n2, n3, n4): rates ra (controls, n1, n2, 4) of the
    (axis 0, axis 1) block and rb (controls, n3, n4, 4) of the (axis 2, axis 3) block, moves
    (down, up) of each axis; axes 1 and 3 periodic, 0 and 2 reflecting."""
    n1, n2, n3, n4 = V.shape
    nc = ra.shape[0]
    for i in range(n1):
        im = i - 1 if i > 0 else 0
        ip = i + 1 if i < n1 - 1 else n1 - 1
        for j in range(n2):
            jm = (j - 1) % n2
            jp = (j + 1) % n2
            for k in range(n3):
                km = max(k - 1, 0)
                kp = min(k + 1, n3 - 1)
                for m in range(n4):
                    mm = m - 1 if m > 0 else n4 - 1
                    mp = m + 1 if m < n4 - 1 else 0
                    best = 1e300
                    for c in range(nc):
                        a0 = ra[c, i, j, 0]; a1 = ra[c, i, j, 1]; a2 = ra[c, i, j, 2]; a3 = ra[c, i, j, 3]
                        b0 = rb[c, k, m, 0]; b1 = rb[c, k, m, 1]; b2 = rb[c, k, m, 2]; b3 = rb[c, k, m, 3]
                        q = a0 + a1 + a2 + a3 + b0 + b1 + b2 + b3
                        s = (a0 * V[im, j, k, m] + a1 * V[ip, j, k, m] + a2 * V[i, jm, k, m]
                             + a3 * V[i, jp, k, m] + b0 * V[i, j, km, m] + b1 * V[i, j, kp, m]
                             + b2 * V[i, j, k, mm] + b3 * V[i, j, k, mp])
                        v = (s + cost_dt) / q
                        if v < best:
                            best = v
                    V[i, j, k, m] = best


def yardstick_seconds(shape: tuple[int, int, int, int], controls: int, repeat: int = 7) -> float:
    """Best of ``repeat`` yardstick sweeps on a grid of ``shape`` (seconds), one thread."""
    import numba

    numba.set_num_threads(1)
    rng = np.random.default_rng(0)
    ra = rng.uniform(0.1, 1.0, (controls, shape[0], shape[1], 4))
    rb = rng.uniform(0.1, 1.0, (controls, shape[2], shape[3], 4))
    V = rng.uniform(0.0, 1.0, shape)
    yardstick_sweep(V[:2, :2, :2, :3].copy(), ra[:, :2, :2].copy(), rb[:, :2, :3].copy(), 1.0)  # compile
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        yardstick_sweep(V, ra, rb, 1.0)
        best = min(best, time.perf_counter() - t)
    return best


def solve_once(points: int, angle: float, controls: str, out: Path, extra: list[str] = (),
               code: Path = ROOT) -> tuple[float, float, float, dict]:
    """Solve the navigation table on the reduced grid in a child process, one thread, by the
    package in ``code`` (a checkout). Returns (summed solver_seconds, wall seconds, peak RSS in
    bytes, {dataset: sweeps}). The config is the checkout's own configs/ch11_navigation.yaml."""
    import h5py

    sets = [f"grid.r_w.points={points}", f"grid.r_o.points={points}", f"grid.phi_w.step={angle}*deg",
            f"grid.phi_o.step={angle}*deg", f"model.controls=[{controls}]", *extra]
    config = code / CONFIG.relative_to(ROOT)  # the checkout's own config: its settings as shipped
    cmd = [sys.executable, "-m", "dubins_nav.cli.main", "solve", "navigation", str(config), "-o", str(out),
           "--threads", "1", "-q", "--force"] + [a for s in sets for a in ("--set", s)]
    env = dict(os.environ, NUMBA_NUM_THREADS=os.environ.get("NUMBA_NUM_THREADS", "2"), PYTHONPATH=str(code))
    t = time.perf_counter()
    proc = subprocess.Popen(cmd, cwd=code, env=env)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"solve failed: {' '.join(cmd)}")
    seconds, sweeps = 0.0, {}
    with h5py.File(out, "r") as f:
        for name in ("value", "time"):
            seconds += float(f[name].attrs["solver_seconds"])
            sweeps[name] = int(f[name].attrs["solver_sweeps"])
    return seconds, wall, usage.ru_maxrss * 1024.0, sweeps


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--points", default="21,41", help="points per r axis, comma list of two")
    ap.add_argument("--angle", type=float, default=10.0, help="bearing step (degrees)")
    ap.add_argument("--controls", default="-1,0,1", help="the turn rates (model.controls)")
    ap.add_argument("--baseline", type=Path, default=None,
                    help="a checkout of the code to compare against in this command (git worktree add DIR COMMIT)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="more config overrides")
    ap.add_argument("--out", default=str(ROOT / "results/bench_lean4d.csv"))
    args = ap.parse_args()
    n_u = len(args.controls.split(","))
    codes = [("this", ROOT)] + ([("baseline", args.baseline.resolve())] if args.baseline else [])
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for n in (int(p) for p in args.points.split(",")):
            a = int(round(360 / args.angle))
            shape = (n, a, n, a)
            cells = int(np.prod(shape))
            stick = yardstick_seconds(shape, n_u)
            for label, code in codes:  # the code compared, alternated with this one on each grid
                solver, wall, rss, sweeps = solve_once(n, args.angle, args.controls, Path(tmp) / f"nav{n}.h5",
                                                       args.set, code)
                stick = min(stick, yardstick_seconds(shape, n_u))  # the quietest sweep of the command
                rows.append({"code": label, "grid": "x".join(map(str, shape)), "cells": cells, "controls": n_u,
                             "solver_seconds": round(solver, 3), "wall_seconds": round(wall, 2),
                             "value_sweeps": sweeps["value"], "time_sweeps": sweeps["time"],
                             "peak_rss_mib": round(rss / 2**20, 1)})
                print(f"{label}: {rows[-1]['grid']}: {cells:,} cells, solve {solver:.2f} s (wall {wall:.1f} s, "
                      f"sweeps value {sweeps['value']} time {sweeps['time']}); peak RSS {rss / 2**20:.0f} MiB",
                      flush=True)
            for row in rows[-len(codes):]:
                row["yardstick_sweep_s"] = round(stick, 5)
                row["yardstick_sweeps"] = round(row["solver_seconds"] / stick, 1)
                print(f"{row['code']}: {row['grid']}: {row['yardstick_sweeps']} yardstick sweeps of {stick * 1e3:.1f} ms")
    for label, _ in codes:
        mine = [r for r in rows if r["code"] == label]
        for r in mine:
            r["rss_growth_bytes_per_cell"] = ""
        if len(mine) == 2:
            growth = (mine[1]["peak_rss_mib"] - mine[0]["peak_rss_mib"]) * 2**20 / (mine[1]["cells"] - mine[0]["cells"])
            mine[1]["rss_growth_bytes_per_cell"] = round(growth, 1)
            print(f"{label}: peak RSS grows by {growth:.1f} bytes a cell between {mine[0]['grid']} and {mine[1]['grid']}")
    write_csv(rows, Path(args.out))


if __name__ == "__main__":
    main()
