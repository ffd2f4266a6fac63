"""Solves on MPI ranks against one process, in one command: speed, halo exchanges, memory per cell.

For each ``--points`` N (points per r axis of ``configs/ch11_navigation.yaml``; bearings every
``--angle`` degrees; with ``--problem tracking`` of ``configs/ch10_tracking_paper.yaml``, r_o at
half of N), on this machine:

- one process with ``--threads T`` (T = ``--ranks``: the same cores), then
- ``mpiexec -n T dubins-nav solve ... --threads 1``,

each command under ``/usr/bin/time`` (every rank's own peak RSS). Rows: cells, wall seconds of the
command, summed ``solver_seconds`` (value and time), sweeps, the halo exchanges and their seconds
(rank 0's), each process's peak RSS, and the largest difference of the ranks' table from the one
process's over the finite cells (relative to the largest value). Then the speed ratio (one
process's seconds over the ranks', so above 1 the ranks are faster) and, between the two grids, the
growth of peak RSS per cell of one process and of the largest rank, and their ratio. Writes
results/bench_mpi.csv.

    .venv/bin/python bench/mpi.py [--problem navigation|tracking] [--points 21,41] [--angle 10] [--ranks 2]
        [--set KEY=VALUE ...]
"""

from __future__ import annotations

import argparse
import csv
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from results import write_csv  # bench/results.py (the script's folder is on sys.path)

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
# problem -> (config, the overrides of its reduced grid with N points per r axis and A-degree angles)
CASES = {
    "navigation": (ROOT / "configs/ch11_navigation.yaml",
                   lambda n, a: [f"grid.r_w.points={n}", f"grid.r_o.points={n}", f"grid.phi_w.step={a}*deg",
                                 f"grid.phi_o.step={a}*deg"]),
    "tracking": (ROOT / "configs/ch10_tracking_paper.yaml",
                 lambda n, a: [f"grid.r_T.points={n}", f"grid.r_o.points={n // 2}", f"grid.phi_T.step={a}*deg",
                               f"grid.phi_o.points={round(360 / a)}"]),
}


def solve(problem: str, points: int, angle: float, ranks: int, threads: int, out: Path, extra: list[str]) -> dict:
    """One solve of the problem's table on the reduced grid: ``ranks`` 1 is one process with
    ``threads`` threads (the cores the ranks take), else ``mpiexec -n ranks`` with one thread each."""
    import h5py

    config, grid_sets = CASES[problem]
    sets = [*grid_sets(points, angle), *extra]
    args = ["solve", problem, str(config), "-o", str(out), "-q", "--force"] + [a for s in sets for a in ("--set", s)]
    rss = Path(tempfile.mkdtemp()) / "rss"
    timed = ["/usr/bin/time", "-a", "-o", str(rss), "-f", "%M"]
    if ranks == 1:
        cmd = timed + [str(BIN / "dubins-nav"), *args, "--threads", str(threads)]
    else:
        cmd = [str(BIN / "mpiexec"), "-n", str(ranks)] + timed + [str(BIN / "dubins-nav"), *args, "--threads", "1"]
    env = dict(os.environ, NUMBA_NUM_THREADS=str(threads))
    t = time.perf_counter()
    subprocess.run(cmd, cwd=ROOT, env=env, check=True)
    wall = time.perf_counter() - t
    peaks = [int(x) * 1024 for x in rss.read_text().split()]
    row = {"problem": problem, "ranks": ranks, "threads": threads if ranks == 1 else 1, "wall_s": round(wall, 2)}
    with h5py.File(out, "r") as f:
        g = f["value"]
        row["cells"] = int(np.prod(g.shape))
        row["grid"] = "x".join(map(str, g.shape))
        row["controls"] = int(np.asarray(f.attrs["controls"]).size)
        solved = [n for n in ("value", "time") if n in f]
        row["solver_s"] = round(sum(float(f[n].attrs["solver_seconds"]) for n in solved), 2)
        row["sweeps"] = sum(int(f[n].attrs["solver_sweeps"]) for n in solved)
        if ranks > 1:
            exchanges = sum(int(f[n].attrs["solver_halo_exchanges"]) for n in solved)
            seconds = sum(float(f[n].attrs["solver_halo_seconds"]) for n in solved)
            row["halo_exchanges"] = exchanges
            row["halo_ms_per_sweep"] = round(1e3 * seconds / max(exchanges, 1), 3)
    row["peak_rss_mib"] = round(max(peaks) / 2**20, 1)
    row["rank_peaks_mib"] = " ".join(f"{p / 2**20:.1f}" for p in peaks)
    return row


def difference(a: Path, b: Path) -> float:
    """The largest |a - b| over the finite cells of value and time, relative to the largest |a|."""
    import h5py

    worst = 0.0
    with h5py.File(a) as fa, h5py.File(b) as fb:
        for name in (n for n in ("value", "time") if n in fa):
            x, y = fa[name][...].astype(float), fb[name][...].astype(float)
            ok = np.isfinite(x) & np.isfinite(y)
            worst = max(worst, float(np.abs(x - y)[ok].max() / np.abs(x[ok]).max()))
    return worst


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--problem", default="navigation", choices=sorted(CASES))
    ap.add_argument("--points", default="21,41", help="points per r axis, comma list (two for the memory growth)")
    ap.add_argument("--angle", type=float, default=10.0, help="bearing step (degrees)")
    ap.add_argument("--ranks", type=int, default=2, help="MPI ranks (and the one process's threads)")
    ap.add_argument("--set", action="append", default=[], help="a config override for every solve")
    ap.add_argument("--out", default=str(ROOT / "results/bench_mpi.csv"))
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for points in (int(p) for p in args.points.split(",")):
            one = solve(args.problem, points, args.angle, 1, args.ranks, Path(tmp) / "one.h5", args.set)
            many = solve(args.problem, points, args.angle, args.ranks, args.ranks, Path(tmp) / "many.h5", args.set)
            many["max_rel_difference"] = f"{difference(Path(tmp) / 'one.h5', Path(tmp) / 'many.h5'):.2g}"
            many["speed_vs_threads"] = round(one["solver_s"] / many["solver_s"], 3)
            many["wall_speed_vs_threads"] = round(one["wall_s"] / many["wall_s"], 3)
            for row in (one, many):
                print(row)
            rows += [one, many]
    ones, manys = rows[0::2], rows[1::2]
    if len(ones) == 2:
        def growth(pair):
            return (pair[1]["peak_rss_mib"] - pair[0]["peak_rss_mib"]) * 2**20 / (pair[1]["cells"] - pair[0]["cells"])
        g1, gp = growth(ones), growth(manys)
        ones[1]["rss_growth_bytes_per_cell"], manys[1]["rss_growth_bytes_per_cell"] = round(g1, 2), round(gp, 2)
        manys[1]["rss_growth_vs_one_process"] = round(gp / g1, 3)
        print(f"peak RSS growth per cell: one process {g1:.2f} B, largest of {args.ranks} ranks {gp:.2f} B "
              f"({gp / g1:.3f}x); solver speed of the ranks against {args.ranks} threads: "
              + ", ".join(f"{r['grid']} {r['speed_vs_threads']}" for r in manys))
    out = Path(args.out)
    if out.exists():  # the other problem's rows stay
        with open(out) as fh:
            rows = [r for r in csv.DictReader(fh) if r.get("problem") in CASES and r["problem"] != args.problem] + rows
    write_csv(rows, out)


if __name__ == "__main__":
    main()
