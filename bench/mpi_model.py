"""A model of the solve's time on P MPI ranks, from the rate one rank measured (bench/mpi.py).

For a table whose solved grid (the mirror half) has N cells, U controls and rows of R cells along
axis 0 (the axis the ranks cut), on P ranks:

    t_sweep(P) = c U N_P + e t_halo(P),   N_P = the largest rank's cells (its rows and two halo rows)
    t_halo(P)  = 2 (alpha + 8 R / beta) + alpha ceil(log2 P)
    t_solve(P) = S t_sweep(P)

c: the seconds a rank takes per cell and control in a sweep, its halo time taken out (the problem's
largest grid's rank row of results/bench_mpi.csv); alpha: the network's latency (2 us); beta: its
bandwidth (the parameter: 1.25 GB/s for 10 GbE, 12.5 GB/s for 100 Gb InfiniBand); the halo
term: a row of float64 each way to each neighbour (both neighbours at once, counted twice for a
link that is not full duplex), then the max-reduction of the sweep's change; e: the exchanges per
counted sweep the rank row measured (the fixed-policy sweeps of ``solver.policy_sweeps`` and
BiCGSTAB's pairs exchange too); S: the sweeps of one
process's solve (the dry run's estimate), taken not to grow with P (bench/mpi.py: 2 ranks took
no more sweeps than one process). The slabs cut axis 0 only, and a rank needs two rows, so P is at
most R0 / 2 (R0 rows): beyond it the model says so rather than extrapolate. Memory per rank is
``problems.rank_bytes``, as the solve checks it. Writes results/mpi_model.csv.

    .venv/bin/python bench/mpi_model.py [--ranks 2,4,...,256] [--bench results/bench_mpi.csv]
"""

from __future__ import annotations

import argparse
import csv
import math
from pathlib import Path

from results import write_csv  # bench/results.py

ROOT = Path(__file__).resolve().parents[1]
ALPHA = 2e-6
BANDWIDTHS = {"10GbE": 1.25e9, "IB100": 12.5e9}
# (label, problem, config, overrides, sweeps of one process: the dry run's estimate on that config)
CASES = (
    ("chapter 10, text's resolution", "tracking", "configs/ch10_tracking_paper.yaml", [], 555),
    ("chapter 11, 2-degree angles", "navigation", "configs/ch11_navigation.yaml",
     ["grid.phi_w.step=2*deg", "grid.phi_o.step=2*deg"], None),
)


def rank_rate(bench: Path, problem: str) -> tuple[float, dict, float]:
    """(c, the row, e): c the seconds per cell and control per counted sweep, halo time out, of the
    problem's largest grid's rank row (a sweep as the solver counts it: with
    ``solver.policy_sweeps`` its fixed-policy sweeps are in it, as they are in the dry run's
    estimate of the sweeps); e its halo exchanges per counted sweep."""
    with open(bench) as fh:
        rows = [r for r in csv.DictReader(fh) if int(r["ranks"]) > 1 and r.get("problem") == problem]
    if not rows:
        raise SystemExit(f"{bench}: no rank rows of {problem}; run bench/mpi.py --problem {problem} first")
    from dubins_nav.grid import Axis, Grid
    from dubins_nav.mca.ranks import largest_share

    row = max(rows, key=lambda r: int(r["cells"]))
    n1, n2, n3, n4 = (int(x) for x in row["grid"].split("x"))
    half = n1 * (n2 // 2 + 1) * n3 * n4  # the mirror half's cells
    e = int(row["halo_exchanges"]) / int(row["sweeps"])
    per_sweep = float(row["solver_s"]) / int(row["sweeps"]) - e * float(row["halo_ms_per_sweep"]) / 1e3
    cells = half * largest_share(Grid((Axis.span("r", 0.0, 1.0, n1),)), int(row["ranks"]))  # its rows decide
    return per_sweep / (cells * int(row["controls"])), row, e


def main() -> None:
    from dubins_nav import config, problems
    from dubins_nav.mca.ranks import largest_share

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--ranks", default="2,4,8,16,32,64,128,256")
    ap.add_argument("--bench", default=str(ROOT / "results/bench_mpi.csv"))
    ap.add_argument("--out", default=str(ROOT / "results/mpi_model.csv"))
    args = ap.parse_args()
    rows = []
    for label, name, path, sets, sweeps in CASES:
        c, measured, e = rank_rate(Path(args.bench), name)
        print(f"{name}: {c * 1e9:.2f} ns per cell and control per sweep on a rank (from {measured['grid']}, "
              f"{measured['date']})")
        cfg, _ = config.load(ROOT / path, sets, problem=name)
        p = problems.problem(name)
        g = p.grid(cfg)
        solved = p.module.solved_grid(cfg, g)
        U = len(cfg.model.turn_rates)
        if sweeps is None:
            from dubins_nav.problems.estimate import estimate

            est = estimate(name, cfg)
            sweeps = int(sum(est.sweeps) / 2) if est.sweeps else 0
        R0, R = solved.shape[0], solved.size // solved.shape[0]
        for P in (int(x) for x in args.ranks.split(",")):
            row = {"case": label, "grid": "x".join(map(str, g.shape)), "solved": "x".join(map(str, solved.shape)),
                   "ranks": P, "sweeps": sweeps, "ns_per_cell_control": round(c * 1e9, 2),
                   "exchanges_per_sweep": round(e, 2), "rate_from": f"{measured['grid']} {measured['date']}"}
            if P > R0 // 2:
                row["note"] = f"more ranks than {R0 // 2} (two rows each of {R0}): needs a cut of a second axis"
                rows.append(row)
                continue
            N_P = solved.size * largest_share(solved, P)
            compute = c * U * N_P
            row["rank_cells"] = int(N_P)
            row["rank_memory_gib"] = round(problems.rank_bytes(name, cfg, P) / 2**30, 2)
            for net, beta in BANDWIDTHS.items():
                halo = e * (2 * (ALPHA + 8 * R / beta) + ALPHA * math.ceil(math.log2(P)))
                row[f"sweep_s_{net}"] = round(compute + halo, 3)
                row[f"halo_share_{net}"] = round(halo / (compute + halo), 3)
                row[f"solve_h_{net}"] = round(sweeps * (compute + halo) / 3600, 2)
            rows.append(row)
            print(row)
    write_csv(rows, Path(args.out))


if __name__ == "__main__":
    main()
