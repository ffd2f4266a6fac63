"""The outer boundary r = R_max: the project's reflecting chain state against the dissertation's rows.

The chain reflects a move off the last row back into the cell (a self-loop, ``End("reflect")``);
the dissertation writes ``V(R_max) = V(R_max - dr)`` (section 4.3, also for T): the last row is a
copy of the one below. The obstacle hazard absorbs a move beyond the last row into H = 0; section
5.4 writes ``H(R_max) = 0`` on the last row itself. This script solves each problem both ways with
the same engine and settings and reports how far the value V and the expected time T move
(docs/model.md#the-outer-boundary quotes these numbers):

- copied row: the last row's every rate is replaced by one move to the row below with rate K / dr
  (K = 1e6), so p = 1 and dt = dr / K (a few 1e-8 s): V(R_max) = V(R_max - dr) + O(dt);
- H = 0 on the row: the last row becomes terminal with value 0.

    python bench/rmax_boundary.py                   # coarse inspection + the planar paper grids
    python bench/rmax_boundary.py --inspection paper-r   # 100 x 36 x 36 (~2 min on one thread)

Writes results/bench_rmax_boundary.csv. Accuracy, not speed: single thread is fine.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from results import write_csv  # bench/results.py (the script's folder is on sys.path)
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from dubins_nav import config  # noqa: E402
from dubins_nav.grid import Grid  # noqa: E402
from dubins_nav.mca import BlockModel, build_chain  # noqa: E402
from dubins_nav.pipeline import solve_min_time  # noqa: E402
from dubins_nav.problems import inspection, obstacle, waypoint  # noqa: E402
from dubins_nav.problems.planar import planar_drift  # noqa: E402
from dubins_nav.problems.relative import relative_drift  # noqa: E402
from dubins_nav.progress import SweepProgress  # noqa: E402

K = 1e6  # speed of the copy move (length/s): dt = dr / K on the last row

INSPECTION_GRIDS = {
    "coarse": ["grid.r.points=50", "grid.phi.step=10*deg", "grid.alpha.step=10*deg"],
    "paper-r": ["grid.phi.step=10*deg", "grid.alpha.step=10*deg"],
    "paper": [],
}


def copy_row(drifts, diffusions, shape):
    """Drifts and variance rates with the last r row replaced by a single fast move to the row
    below (r is axis 0; drifts are (U, *shape))."""
    out_b = [np.array(b, dtype=float) for b in drifts]
    out_s = [np.array(np.broadcast_to(s, shape), dtype=float) for s in diffusions]
    for a, (b, s) in enumerate(zip(out_b, out_s)):
        b[:, -1] = -K if a == 0 else 0.0
        s[-1] = 0.0
    return tuple(out_b), tuple(out_s)


def inspection_chain(cfg, variant: str):
    m = inspection.model(cfg)

    def chain_for(g: Grid):
        if variant == "reflect":
            return inspection.chain(cfg, g)
        b = relative_drift(g, np.array(m.controls), m.v_self, m.v_other)
        b, s = copy_row(b, (0.0, 0.0, m.var), g.shape)
        sets = inspection.sets(cfg, g)
        tail, penalty = sets.target, sets.penalty
        return build_chain(g, [BlockModel(0, 3, b, s, cost=1.0)], np.array(m.controls), tail | penalty,
                           np.where(penalty, cfg.model.penalty, 0.0))

    return chain_for


def waypoint_chain(cfg, variant: str):
    m = cfg.model

    def chain_for(g: Grid):
        if variant == "reflect":
            return waypoint.chain(cfg, g)
        controls = np.array(m.turn_rates)
        b, s = planar_drift(g, controls, m.v, m.sigma_w)
        b, s = copy_row(b, s, g.shape)
        return build_chain(g, [BlockModel(0, 2, b, s, cost=1.0)], controls, waypoint.sets(cfg, g).target, 0.0)

    return chain_for


def obstacle_chain(cfg, variant: str):
    m = cfg.model

    def chain_for(g: Grid):
        if variant == "reflect" or variant == "absorb":
            return obstacle.chain(cfg, g)
        controls = np.array(m.turn_rates)
        b, s = planar_drift(g, controls, m.v, m.sigma)
        sets = obstacle.sets(cfg, g)
        collision, safe = sets.collision, sets.safe
        if variant == "row-zero":  # section 5.4 as printed: H(R_max) = 0 on the last row
            last = np.zeros(g.shape, dtype=bool)
            last[-1] = True
            term = collision | (last & ~collision)
            return build_chain(g, [BlockModel(0, 2, b, s, cost=0.0)], controls, term,
                               np.where(collision, m.penalty, 0.0))
        b, s = copy_row(b, s, g.shape)
        return build_chain(g, [BlockModel(0, 2, b, s, cost=1.0)], controls, collision | safe,
                           np.where(collision, m.penalty, 0.0))

    return chain_for


def compare(name, grid, ours, theirs, free, M=None):
    """Rows of differences of V and T between two solves, over free cells, by r band."""
    r = grid.axes[0].coords()
    rr = np.broadcast_to(r.reshape((-1,) + (1,) * (len(grid.shape) - 1)), grid.shape)
    rows = []
    for what, a, b in (("V", ours.value.V, theirs.value.V), ("T", ours.time.V, theirs.time.V)):
        d = np.abs(a - b)
        scale = np.maximum(np.abs(a), 1e-12)
        # how deep the difference reaches: the smallest r of a row whose largest relative
        # difference (over its free cells) exceeds each threshold
        row_rel = np.array([(d[i][free[i]] / scale[i][free[i]]).max() if free[i].any() else 0.0
                            for i in range(len(r))])
        reach = {f"r_from_{t:g}": (float(r[np.argmax(row_rel > t)]) if (row_rel > t).any() else float("nan"))
                 for t in (1e-6, 1e-4, 1e-3)}
        for band, sel in (("all", free), ("r<=1.1", free & (rr <= 1.1 + 1e-9)),
                          ("r>1.1", free & (rr > 1.1 + 1e-9)),
                          ("below last", free & (rr < r[-1] - 1e-9)),
                          ("last row", free & (rr >= r[-1] - 1e-9))):
            if not sel.any():
                continue
            rel = d[sel] / scale[sel]
            # the copied row's control is arbitrary (its one move ignores u): compare policies below it
            below = sel & (rr < r[-1] - 1e-9)
            differs = (float(np.mean(ours.value.policy[below] != theirs.value.policy[below]))
                       if below.any() else float("nan"))
            rows.append({"problem": name, "grid": "x".join(map(str, grid.shape)), "quantity": what,
                         "band": band, "max_abs": float(d[sel].max()), "max_rel": float(rel.max()),
                         "median_rel": float(np.median(rel)),
                         "policy_differs": differs, **reach})
    for k, res in (("ours", ours), ("theirs", theirs)):
        for part in ("value", "time"):
            st = getattr(res, part).stats
            print(f"  {name} {k} {part}: {st.sweeps} sweeps, residual {st.residual:.1e}, "
                  f"error_estimate {st.error_estimate:.1e}, converged {st.converged}, {st.seconds:.1f} s")
    return rows


def run(name, cfg, chain_factory, variants, free_of, progress):
    mod = {"inspection": inspection, "waypoint": waypoint, "obstacle": obstacle}[name.split()[0]]
    grid = mod.grid(cfg)
    above = cfg.model.penalty if hasattr(cfg.model, "penalty") else waypoint.upper_time(cfg)
    sols = [solve_min_time(chain_factory(cfg, v), grid, cfg.solver, above, progress, f"{name} {v}")
            for v in variants]
    return compare(f"{name} ({variants[0]} vs {variants[1]})", grid, sols[0], sols[1], free_of(cfg, grid))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--inspection", choices=sorted(INSPECTION_GRIDS), default="coarse")
    ap.add_argument("--skip-inspection", action="store_true")
    ap.add_argument("-o", default=str(ROOT / "results" / "bench_rmax_boundary.csv"))
    args = ap.parse_args(argv)
    progress = SweepProgress(quiet=True)
    rows = []

    wp, _ = config.load(ROOT / "configs" / "ch8_waypoint_wind.yaml")
    rows += run("waypoint wind", wp, waypoint_chain, ("reflect", "copy"),
                lambda c, g: ~waypoint.target(c, g), progress)
    safe, _ = config.load(ROOT / "configs" / "ch8_obstacle_safe.yaml")
    rows += run("obstacle safe", safe, obstacle_chain, ("reflect", "copy"),
                lambda c, g: ~(obstacle.sets(c, g).collision | obstacle.sets(c, g).safe), progress)
    haz, _ = config.load(ROOT / "configs" / "ch5_obstacle.yaml")
    rows += run("obstacle hazard", haz, obstacle_chain, ("absorb", "row-zero"),
                lambda c, g: ~obstacle.sets(c, g).collision, progress)
    if not args.skip_inspection:
        ins, _ = config.load(ROOT / "configs" / "ch9_inspection.yaml", INSPECTION_GRIDS[args.inspection])
        rows += run("inspection", ins, inspection_chain, ("reflect", "copy"),
                    lambda c, g: ~(inspection.sets(c, g).target | inspection.sets(c, g).penalty), progress)

    print(f"{'problem':<52} {'grid':>10} {'q':>2} {'band':>10} {'max |d|':>10} {'max rel':>9} "
          f"{'median rel':>10} {'policy':>7}  r where rel > 1e-6 1e-4 1e-3")
    for r in rows:
        print(f"{r['problem']:<52} {r['grid']:>10} {r['quantity']:>2} {r['band']:>10} {r['max_abs']:10.3e} "
              f"{r['max_rel']:9.2e} {r['median_rel']:10.2e} {r['policy_differs']:7.2%}  "
              f"{r['r_from_1e-06']:.3f} {r['r_from_0.0001']:.3f} {r['r_from_0.001']:.3f}")
    out = Path(args.o)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_csv(rows, out)  # bench/results.py: + date, commit, machine
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
