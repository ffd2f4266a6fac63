#!/usr/bin/env python
"""docs/results.md from the CSVs the benches write (``make bench-report``).

Reads every bench CSV present under ``results/`` (the benches of ``CATALOGUE`` and any other
``results/bench_*.csv``) and writes one table per bench, each row with the ``date``, ``commit``
and ``machine`` it was measured on (bench/results.py adds them). A bench whose CSV is not there
yet gets a line naming the command that makes it. The page is generated: edit this script or run
the benches again, not the page.

    .venv/bin/python bench/report.py [--results results] [--out docs/results.md]
"""

from __future__ import annotations

import argparse
import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path

from results import ROOT, STAMP  # the columns every bench row carries (bench/results.py)


@dataclass(frozen=True)
class Bench:
    title: str
    csv: str      # file name under the results folder
    command: str  # what writes it
    what: str     # one sentence: what a row measures
    record: bool = False  # a committed record under bench/records/ (what no bench can write again)


CATALOGUE = (
    Bench("Solver", "bench_solver.csv", "make bench",
          "Whole solves (value, then the expected time) per case and method: the reference "
          "`gauss-seidel` engine, the default `line` method and its variants, and pymdptoolbox's "
          "value iteration on the same chain (bench/solver.py)."),
    Bench("4-D solve against its floor", "bench_lean4d.csv", ".venv/bin/python bench/lean4d.py",
          "A chapter 11 navigation solve (value and time, one thread) in sweeps of the plainest "
          "Gauss-Seidel kernel of such a chain on the same grid, and the growth of its peak RSS "
          "per grid cell between two grids (bench/lean4d.py)."),
    Bench("MPI ranks", "bench_mpi.csv", "make bench-mpi",
          "A chapter 11 navigation solve and a chapter 10 shadow-table solve (reduced grids) on "
          "MPI ranks (one thread each) against one process with "
          "as many threads, same grid, same command: seconds and their ratio, sweeps, the halo "
          "exchange per sweep, each process's peak RSS, the ranks' table against the one "
          "process's, and the growth of peak RSS per cell between two grids (bench/mpi.py)."),
    Bench("MPI scaling model", "mpi_model.csv", "make bench-mpi",
          "The model of docs/mpi.md#time-on-p-ranks for chapter 10 at the text's resolution and "
          "chapter 11 at 2-degree angles on 2 to 256 ranks, from the rank rate of the largest "
          "grid of the MPI ranks table; the bandwidth a parameter (10 GbE, 100 Gb InfiniBand), "
          "the latency 2 us (bench/mpi_model.py)."),
    Bench("Per sweep", "bench_sweep.csv", "make bench-sweep",
          "One sweep of each kernel against the reference point Gauss-Seidel kernel, same chain, "
          "same values, same process, on 1 thread and on all of numba's threads (bench/sweep.py)."),
    Bench("Error estimates", "bench_honesty.csv", "make bench-honesty",
          "Every stored error estimate of the undiscounted tables on small grids against the "
          "exact error from Howard's policy iteration with sparse direct evaluations "
          "(bench/honesty.py)."),
    Bench("Simulation", "bench_simulation.csv", "make bench-sim",
          "Controller decisions and Monte Carlo runs per second against plain Python loops "
          "(bench/simulation.py)."),
    Bench("Obstacle studies", "bench_obstacles.csv", "make bench-obstacles",
          "The chapter 8 composed controller among N obstacles: decisions and study runs per "
          "second (bench/obstacles.py)."),
    Bench("Decision latency", "bench_latency.csv", "make bench-latency",
          "One call of each library controller (dubins_nav.control), median and 95th percentile, "
          "against the bare function it wraps (bench/latency.py)."),
    Bench("Navigation search", "bench_navigation.csv", "make bench-navigation",
          "The chapter 11 search controllers, compiled against the plain-Python reference "
          "(bench/navigation.py)."),
    Bench("Navigation planner", "bench_planner.csv", "make bench-navigation",
          "The planner of `search.on_failure: planner`, compiled against a naive one, path "
          "lengths compared (bench/navigation.py)."),
    Bench("Shadows", "bench_shadows.csv", "make bench-shadows",
          "Chapter 10's shadows and shadow obstacles per simulation step (bench/shadows.py)."),
    Bench("Closed-loop checks", "bench_checks.csv", "make bench-checks",
          "`dubins-nav tables check` on every shipped table it takes (docs/checks.md): the table's "
          "P and T against Monte Carlo of its continuous closed loop from the starts where the "
          "table is uncertain, a row per table (bench/checks.py)."),
    Bench("Theorem 2", "navigation_theorem2.csv", ".venv/bin/python bench/navigation_theorem2.py",
          "Chapter 11's Theorem 2 checked by Monte Carlo on the navigation table "
          "(bench/navigation_theorem2.py)."),
    Bench("Outer boundary", "bench_rmax_boundary.csv", ".venv/bin/python bench/rmax_boundary.py",
          "How far the outer boundary's treatment reaches into the tables "
          "(bench/rmax_boundary.py; docs/model.md#the-outer-boundary)."),
    Bench("Removed solver options", "solver_options_removed.csv",
          "bench/solver.py, before the options were removed",
          "The solver options that lost at the paper's resolution, measured against the default "
          "`line` method in the same run before they were removed (`solver.method: multigrid`, "
          "`solver.anderson`, `solver.correction: global`); kept as a record in "
          "bench/records/.", record=True),
    Bench("Paper-resolution solves", "paper_solves.csv",
          "dubins-nav solve navigation / tracking on the paper configs (recorded runs)",
          "Whole solves of chapter 11's 101 x 72 x 101 x 72 navigation table and chapter 10's "
          "shipped 81x72x51x72 shadow table under `/usr/bin/time -v`, the latest run of each "
          "configuration: the estimate printed before the solve, the peak RSS, the sweeps, the "
          "solve's seconds (value + time) and the wall time. Rows ran on different days, machines "
          "and code, so their seconds are no ratio except for rows run back to back (the notes "
          "say so); sweeps, peak RSS and estimates are comparable. Kept as a record in "
          "bench/records/.",
          record=True),
)
RECORDS = ROOT / "bench/records"


def _cell(text: str) -> str:
    """A CSV value as a Markdown table cell: numbers to 4 significant digits, pipes escaped."""
    text = (text or "").strip()
    try:
        x = float(text)
    except ValueError:
        return text.replace("|", "\\|").replace("\n", " ")
    if text.lower() in ("nan", "inf", "-inf", "true", "false") or not math.isfinite(x):
        return text
    if x == int(x) and abs(x) < 1e15 and "." not in text and "e" not in text.lower():
        return text
    return f"{x:.4g}"


def _read(path: Path) -> tuple[list[str], list[dict]]:
    with open(path, newline="") as fh:
        reader = csv.DictReader(fh)
        rows = list(reader)
        return list(reader.fieldnames or []), rows


def table(path: Path) -> list[str]:
    """Markdown lines of one CSV's table: the date, commit and machine first (empty for rows a
    bench wrote before it recorded them), then the bench's own columns."""
    fields, rows = _read(path)
    if not rows:
        return ["The CSV holds no rows."]
    columns = list(STAMP) + [f for f in fields if f not in STAMP]
    lines = ["| " + " | ".join(columns) + " |", "|" + " --- |" * len(columns)]
    for row in rows:
        lines.append("| " + " | ".join(_cell(row.get(c, "")) for c in columns) + " |")
    if any(not row.get("commit") for row in rows):
        lines += ["", "Rows without a date, commit and machine were written before the benches "
                  "recorded them."]
    return lines


def report(results: Path) -> str:
    """The text of docs/results.md from the CSVs under ``results``."""
    known = {b.csv for b in CATALOGUE}
    extra = sorted(p.name for p in results.glob("bench_*.csv") if p.name not in known)
    benches = list(CATALOGUE) + [Bench(name[len("bench_"):-len(".csv")].replace("_", " ").capitalize(),
                                       name, "the bench that writes it", "") for name in extra]
    out = ["# Measured results", "",
           "Generated by `make bench-report` (`bench/report.py`) from the CSVs the benches write "
           "under `results/`; do not edit it by hand: run a bench, then `make bench-report`. Each "
           "row says the date, the commit and the machine it was measured on. A ratio against a "
           "baseline was measured in the same run; absolute seconds are only comparable between "
           "rows of the same machine, and a shared machine's timings move from run to run. What "
           "the engine does and why is in [engine.md](engine.md).", ""]
    def where(b: Bench) -> Path:
        return (RECORDS if b.record else results) / b.csv

    present = [b for b in benches if where(b).is_file()]
    out += ["Contents: " + " · ".join(f"[{b.title}](#{_anchor(b.title)})" for b in benches), ""]
    for b in benches:
        out += [f"## {b.title}", ""]
        if b.what:
            out += [b.what, ""]
        path = where(b)
        if b in present:
            folder = "bench/records" if b.record else "results"
            out += [f"`{folder}/{b.csv}`, written by `{b.command}`:", ""]
            out += table(path)
        else:
            out += [f"No results yet: `{b.command}` writes `results/{b.csv}`, then "
                    "`make bench-report` adds its table here."]
        out.append("")
    if not present:
        out += ["(No bench has written its CSV yet.)", ""]
    return "\n".join(out).rstrip("\n") + "\n"


def _anchor(title: str) -> str:
    """GitHub's anchor of a heading."""
    keep = "".join(ch for ch in title.lower() if ch.isalnum() or ch in " -_")
    return keep.replace(" ", "-")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", default=str(ROOT / "results"), help="the folder the benches write to")
    ap.add_argument("--out", default=str(ROOT / "docs/results.md"))
    args = ap.parse_args(argv)
    text = report(Path(args.results))
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(out.suffix + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, out)
    shown = sum(1 for b in CATALOGUE if (Path(args.results) / b.csv).is_file())
    print(f"wrote {out} ({shown} of {len(CATALOGUE)} benches with results)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
