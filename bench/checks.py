"""``dubins-nav tables check`` on every shipped table it checks: each table's P and T against Monte
Carlo of its continuous closed loop (docs/checks.md), summarised a row per table.

For each table that ``make tables`` writes and ``tables check`` takes (waypoint, obstacle,
inspection, navigation; the tail-chase and tracking tables it refuses), where it exists under
``tables/``: ``tables check TABLE --starts K --runs N --seed S`` (the starts where the table is
uncertain, chosen by the command), then from its check.csv: how many starts' table P and T lie
inside the closed loop's 95 % intervals, the mean and largest |P_sim - P_table|, and the mean and
largest |T_sim - T_table| / T_table. A table that is missing is listed with the target that makes
it. Writes results/bench_checks.csv.

    .venv/bin/python bench/checks.py [--starts 8] [--runs 500] [--seed 0] [--workers 2]
"""

from __future__ import annotations

import argparse
import csv
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from results import write_csv  # bench/results.py

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
# the shipped tables tables check takes, as ``make tables`` names them (and the target of a missing one)
TABLES = ("ch5_waypoint", "ch8_waypoint_wind", "ch5_obstacle", "ch8_obstacle_safe", "ch9_inspection",
          "ch11_navigation")


def check(table: Path, args, out: Path) -> dict:
    """One ``tables check`` of ``table`` into ``out``; its check.csv summarised."""
    cmd = [str(BIN / "dubins-nav"), "tables", "check", str(table), "-o", str(out), "--starts", str(args.starts),
           "--runs", str(args.runs), "--seed", str(args.seed), "--workers", str(args.workers), "--force"]
    subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True)
    with open(out / "check.csv") as fh:
        rows = list(csv.DictReader(fh))
    out = {"starts": len(rows), "runs": args.runs, "seed": args.seed}
    if "P_sim" in rows[0]:  # a waypoint table has no hazard, only its time
        p_gap = np.array([abs(float(r["P_sim"]) - float(r["P_table"])) for r in rows])
        out.update(P_inside=f"{sum(int(r['P_inside']) for r in rows)}/{len(rows)}",
                   P_gap_mean=round(float(p_gap.mean()), 4), P_gap_max=round(float(p_gap.max()), 4))
    t_gap = np.array([abs(float(r["T_sim"]) - float(r["T_table"])) / float(r["T_table"]) for r in rows
                      if float(r["T_table"]) > 0 and np.isfinite(float(r["T_sim"]))])
    if t_gap.size:
        out.update(T_inside=f"{sum(int(r['T_inside']) for r in rows)}/{len(rows)}",
                   T_rel_gap_mean=round(float(t_gap.mean()), 4), T_rel_gap_max=round(float(t_gap.max()), 4))
    return out

def main() -> None:
    from dubins_nav.tables import Table

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--starts", type=int, default=8)
    ap.add_argument("--runs", type=int, default=500)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=str(ROOT / "results/bench_checks.csv"))
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name in TABLES:
            table = ROOT / "tables" / f"{name}.h5"
            row = {"table": f"tables/{name}.h5"}
            if not table.exists():
                rows.append({**row, "note": f"missing: make tables/{name}.h5"})
                continue
            t = Table(table)
            row["problem"], row["grid"] = t.attrs["problem"], "x".join(map(str, t.grid.shape))
            row.update(check(table, args, Path(tmp) / name))
            print(row)
            rows.append(row)
    write_csv(rows, Path(args.out))


if __name__ == "__main__":
    main()
