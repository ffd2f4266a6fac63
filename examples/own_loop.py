"""dubins-nav's controllers in your own control loop (no scenario runner, no config files).

Two plain Python loops with their own vehicle kinematics (Euler steps of the Dubins model written
out below) call the library's controllers every sample time:

1. ``obstacles``: a UAV flies to a waypoint past five Brownian obstacles on a waypoint table and
   a hazard obstacle table, the composition (5.38) of ``dubins_nav.control.ObstacleNavigator``;
2. ``intercept``: blue chases three reds with random-walk headings on a tail-chase table, the
   look-ahead (7.48) of ``dubins_nav.control.InterceptController``.

    .venv/bin/python examples/own_loop.py                      # solves tiny tables into tables/examples
    .venv/bin/python examples/own_loop.py --tables DIR --seed 3

Tables missing in ``--tables`` (waypoint.h5, obstacle.h5, tailchase.h5) are solved first from
configs/demo (the tail chase on a tiny grid; a few seconds in all).
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from dubins_nav.control import InterceptController, ObstacleNavigator

ROOT = Path(__file__).resolve().parents[1]
# the demo planar tables as they are (41 x 36 cells, a second each); the tail chase on a tiny grid
TINY = {"waypoint": [], "obstacle": [],
        "tailchase": ["grid.r.points=12", "grid.phi.step=30*deg", "grid.alpha.step=30*deg",
                      "model.tail.phi_max=30*deg", "model.tail.alpha_max=30*deg", "model.tail.r_max=0.4",
                      "solver.coarse_levels=0"]}


def tiny_tables(folder: Path) -> dict[str, Path]:
    """{problem: path}: the tables in ``folder``, solving the missing ones (``dubins-nav solve``)."""
    from dubins_nav.cli.main import run

    folder.mkdir(parents=True, exist_ok=True)
    out = {}
    for problem, sets in TINY.items():
        out[problem] = folder / f"{problem}.h5"
        if not out[problem].exists():
            args = ["solve", problem, str(ROOT / f"configs/demo/{problem}.yaml"), "-o", str(out[problem]), "-q"]
            for s in sets:
                args += ["--set", s]
            if run(args) != 0:
                raise SystemExit(f"could not solve {problem}")
    return out


def step(pose, v: float, u: float, dt: float, substeps: int = 10):
    """The user's own vehicle model: x' = v cos(theta), y' = v sin(theta), theta' = u, by Euler
    substeps (deliberately not dubins-nav's exact arcs)."""
    x, y, th = pose
    h = dt / substeps
    for _ in range(substeps):
        x, y, th = x + h * v * math.cos(th), y + h * v * math.sin(th), th + h * u
    return (x, y, (th + math.pi) % (2 * math.pi) - math.pi)


def fly_obstacles(t: dict[str, Path], rng: np.random.Generator, dt: float = 0.2, max_time: float = 120.0) -> dict:
    """A UAV from the origin to a waypoint 2 m ahead past five Brownian obstacles (d = 0.1 m)."""
    nav = ObstacleNavigator.from_tables(t["waypoint"], t["obstacle"])
    pose, waypoint = (0.0, 0.0, 0.0), np.array([2.0, 0.1])
    obstacles = np.array([[0.4, 0.03], [0.8, -0.25], [1.0, 0.3], [1.4, 0.0], [1.7, 0.35]])
    sigma_o, clock, k, min_dist, latency = 0.039, 0.0, 0, math.inf, []
    outcome = nav.event(pose, waypoint, obstacles) or "timeout"
    while outcome == "timeout" and clock < max_time:
        t0 = time.perf_counter()
        d = nav(pose, waypoint, obstacles)                       # the decision: d.u in rad/s
        latency.append(time.perf_counter() - t0)
        pose = step(pose, nav.speed, d.u, dt)
        obstacles = obstacles + sigma_o * math.sqrt(dt) * rng.standard_normal(obstacles.shape)
        clock, k = clock + dt, k + 1
        min_dist = min(min_dist, float(np.hypot(*(obstacles - pose[:2]).T).min()))
        outcome = nav.event(pose, waypoint, obstacles) or "timeout"
    return {"outcome": outcome, "time": clock, "steps": k, "min_distance": min_dist,
            "median_ms": 1e3 * float(np.median(latency)) if latency else math.nan}


def fly_intercept(t: dict[str, Path], rng: np.random.Generator, dt: float = 0.05, max_time: float = 60.0) -> dict:
    """Blue at the origin against three reds with random-walk headings (sigma_R of the table)."""
    ctl = InterceptController.from_table(t["tailchase"], group="blue")
    v_red, sigma = ctl.table.role.model.v_other, ctl.table.role.model.sigma_other
    blue = (0.0, 0.0, 0.0)
    reds = [(0.8, 0.4, 0.5), (-0.5, 0.9, -1.0), (0.2, -1.0, 2.5)]
    clock, k, targets, latency = 0.0, 0, [], []
    event, which = ctl.event(blue, reds)
    while not event and clock < max_time:
        t0 = time.perf_counter()
        d = ctl(blue, reds)                                      # d.u, and d.red: the red it chases
        latency.append(time.perf_counter() - t0)
        if not targets or targets[-1] != d.red:
            targets.append(d.red)
        blue = step(blue, ctl.speed, d.u, dt)
        reds = [step(r, v_red, 0.0, dt) for r in reds]
        reds = [(x, y, th + sigma * math.sqrt(dt) * rng.standard_normal()) for x, y, th in reds]
        clock, k = clock + dt, k + 1
        event, which = ctl.event(blue, reds)
    return {"outcome": event or "timeout", "time": clock, "steps": k,
            "red": f"R{which + 1}" if which >= 0 else "", "first_target": f"R{targets[0] + 1}" if targets else "",
            "target_switches": len(targets) - 1,
            "median_ms": 1e3 * float(np.median(latency)) if latency else math.nan}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tables", type=Path, default=ROOT / "tables/examples", help="folder of the tables")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--only", choices=("obstacles", "intercept"), help="run one of the two loops")
    args = ap.parse_args(argv)
    t = tiny_tables(args.tables)
    rng = np.random.default_rng(args.seed)
    for name, fly in (("obstacles", fly_obstacles), ("intercept", fly_intercept)):
        if args.only in (None, name):
            res = fly(t, rng)
            print(f"{name}: " + ", ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                                          for k, v in res.items()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
