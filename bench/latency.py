"""Decision latency of the library controllers (dubins_nav.control): the time of one call
``ctl(state)``, median and 95th percentile over many calls after a warm-up (compile time excluded),
against the bare controller function it wraps, timed call by call in alternation on the same states
(so both see the same machine load; the ratio is the library's overhead).

Cases: the intercept look-ahead (7.48) among 4 reds (random reds 0.3-1.5 from blue, as
configs/ch7_intercept_mc.yaml draws them); obstacle navigation (8.38)-(8.39) among 400 obstacles
(the section 8.7 study's world: 20 x 20 m, UAV at the centre, safe table, m = 1000); the chapter 11
search (BFSC, BFS, DFS, n_max 3) among 50 obstacles (configs/ch11_study.yaml's world); and the
chapter 10 shadow-avoiding tracker among 4 buildings (shadows and their obstacles included).

Tables: the paper's (tables/ch7_tailchase.h5, tables/ch8_waypoint_wind.h5,
tables/ch8_obstacle_safe.h5, tables/ch11_navigation.h5) where they exist, else tiny ones solved
from configs/demo into a temporary folder (the output says which; latency hardly depends on the
grid's size: a decision reads a few cells).

    .venv/bin/python bench/latency.py [--calls 2000] [--tailchase PATH] [--out results/bench_latency.csv]
"""

from __future__ import annotations

import argparse
import math
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PAPER = {"tailchase": "tables/ch7_tailchase.h5", "waypoint": "tables/ch8_waypoint_wind.h5",
         "obstacle": "tables/ch8_obstacle_safe.h5", "navigation": "tables/ch11_navigation.h5",
         "shadow": "tables/ch10_tracking_shadow.h5", "orbit": "tables/ch10_tracking_orbit.h5"}
# (problem, demo config, overrides) of the stand-ins
TINY = {"tailchase": ("tailchase", ["grid.r.points=12", "grid.phi.step=30*deg", "grid.alpha.step=30*deg",
                                    "model.tail.phi_max=30*deg", "model.tail.alpha_max=30*deg",
                                    "model.tail.r_max=0.4", "solver.coarse_levels=0"]),
        "waypoint": ("waypoint", []),
        "obstacle": ("obstacle", ["model.model=safe"]),
        "navigation": ("navigation", []),
        "shadow": ("tracking", ["table=shadow"]),
        "orbit": ("tracking", ["table=orbit"])}


def tables(args, tmp: Path) -> dict[str, tuple[Path, str]]:
    """{name: (path, description)}: the given or paper table, else a tiny one solved now."""
    from dubins_nav.cli.main import run
    from dubins_nav.tables import Table

    out = {}
    for name, paper in PAPER.items():
        given = getattr(args, name, None)
        path = Path(given) if given else ROOT / paper
        how = "given" if given else "paper"
        if not path.exists():
            problem, sets = TINY[name]
            path = tmp / f"{name}.h5"
            cmd = ["solve", problem, str(ROOT / f"configs/demo/{problem}.yaml"), "-o", str(path), "-q"]
            for s in sets:
                cmd += ["--set", s]
            if run(cmd) != 0:
                raise SystemExit(f"could not solve the stand-in {name} table")
            how = f"tiny stand-in (configs/demo/{problem}.yaml{' ' + ' '.join(sets) if sets else ''})"
        shape = "x".join(map(str, Table(path).grid.shape))
        out[name] = (path, f"{path.name} {shape} [{how}]")
    return out


def timed(fn, states, calls: int, warmup: int, base=None, base_states=None):
    """Per-call seconds of ``fn(*state)`` (and of ``base(*base_state)`` alternately) over ``calls``
    calls cycling through ``states``, after ``warmup`` untimed calls of each."""
    clock = time.perf_counter_ns
    for k in range(warmup):
        fn(*states[k % len(states)])
        if base is not None:
            base(*base_states[k % len(states)])
    t_fn, t_base = np.empty(calls), np.empty(calls)
    for k in range(calls):
        s = k % len(states)
        t0 = clock()
        fn(*states[s])
        t1 = clock()
        t_fn[k] = t1 - t0
        if base is not None:
            t0 = clock()
            base(*base_states[s])
            t_base[k] = clock() - t0
    return t_fn * 1e-9, (t_base * 1e-9 if base is not None else None)


def row(case, n, table, t, base_name, tb, extra=""):
    r = {"case": case, "N": n, "table": table, "calls": len(t), "median_us": 1e6 * float(np.median(t)),
         "p95_us": 1e6 * float(np.percentile(t, 95)), "mean_us": 1e6 * float(np.mean(t)), "baseline": base_name,
         "baseline_median_us": math.nan, "baseline_p95_us": math.nan, "ratio_median": math.nan, "note": extra}
    if tb is not None:
        r["baseline_median_us"] = 1e6 * float(np.median(tb))
        r["baseline_p95_us"] = 1e6 * float(np.percentile(tb, 95))
        r["ratio_median"] = r["median_us"] / r["baseline_median_us"]
    return r


def bench_intercept(tb, calls, warmup, rng):
    from dubins_nav.control import InterceptController
    from dubins_nav.control.lookahead import lookahead_control
    from dubins_nav.control import compiled
    from dubins_nav.kinematics import place

    path, desc = tb["tailchase"]
    ctl = InterceptController.from_table(path)
    states, rels = [], []
    for _ in range(200):
        own = np.array([0.0, 0.0, rng.uniform(-math.pi, math.pi)])
        r = np.sqrt(rng.uniform(0.3 ** 2, 1.5 ** 2, 4))
        reds = place(own, r, rng.uniform(-math.pi, math.pi, 4), rng.uniform(-math.pi, math.pi, 4))
        states.append((own, reds))
        rels.append((np.ascontiguousarray(ctl.relative(own, reds)),))
    pack, cand = ctl._pack, ctl.candidates
    t, b = timed(ctl, states, calls, warmup, lambda rel: compiled.lookahead(pack, rel, cand, False), rels)
    out = [row("intercept look-ahead (7.48)", 4, desc, t, "compiled.lookahead (the simulator's, relative states given)",
               b, f"{len(cand)} candidates")]
    _, b2 = timed(ctl, states, max(calls // 4, 50), warmup,
                  lambda rel: lookahead_control(ctl.table, rel, cand, "nearest"), rels)
    out.append(row("intercept look-ahead (7.48), numpy reference", 4, desc, b2, "", None,
                   "control/lookahead.py lookahead_control"))
    return out


def bench_obstacles(tb, calls, warmup, rng, n=400):
    from dubins_nav.control import ObstacleNavigator
    from dubins_nav.control.composition import composed_control
    from dubins_nav.control.tracking import relative

    (wp, wdesc), (ob, odesc) = tb["waypoint"], tb["obstacle"]
    nav = ObstacleNavigator.from_tables(wp, ob, buffer=1000.0)
    states, bare = [], []
    for _ in range(200):
        X = np.array([0.0, 0.0, rng.uniform(-math.pi, math.pi)])
        W = rng.uniform(-10, 10, 2)
        O = rng.uniform(-10, 10, (n, 2))
        O = O[np.hypot(*O.T) > nav.obstacle.radius]
        states.append((X, W, O))
        r_o, p_o = relative(X, O)
        near = r_o <= nav.reach_radius
        bare.append(((float(relative(X, W)[0]), float(relative(X, W)[1])), np.column_stack([r_o[near], p_o[near]])))
    t, b = timed(nav, states, calls, warmup,
                 lambda w, o: composed_control(nav.candidates, nav.waypoint, nav.obstacle, w, o, nav.form, 1000.0),
                 bare)
    in_range = float(np.mean([len(o) for _, o in bare]))
    return [row("obstacle navigation (8.38)-(8.39)", n, f"{wdesc} + {odesc}", t,
                "composition.composed_control (obstacles in range given)", b,
                f"{len(nav.candidates)} candidates; {in_range:.1f} obstacles in range on average")]


def bench_search(tb, calls, warmup, rng, n=50):
    from dubins_nav.control import SearchNavigator
    from dubins_nav.control.navigation import decide
    from dubins_nav.control.tracking import relative

    path, desc = tb["navigation"]
    out = []
    for controller in ("bfsc", "bfs", "dfs"):
        nav = SearchNavigator.from_table(path, controller=controller, n_max=3, actions=(-1.0, 0.0, 1.0))
        states, bare = [], []
        for _ in range(100):
            X = np.array([rng.uniform(-1.5, -0.5), rng.uniform(-0.3, 0.3), rng.uniform(-1, 1)])
            W = np.array([0.0, 0.0])
            O = np.column_stack([rng.uniform(-2.5, 1.0, n), rng.uniform(-1.75, 1.75, n)])
            states.append((X, W, O))
            (rw, pw), (ro, po) = relative(X, W), relative(X, O)
            bare.append((float(rw), float(pw), ro, po))
        k = max(calls // 4, 50) if controller != "bfsc" else calls
        t, b = timed(nav, states, k, warmup,
                     lambda rw, pw, ro, po: decide(nav.table, controller, rw, pw, ro, po, nav.actions, 0.1, 3), bare)
        fails = sum(nav(*s).failed for s in states)
        out.append(row(f"chapter 11 search {controller} (11.57)-(11.63)", n, desc, t,
                       "navigation.decide (relative states given)", b,
                       f"n_max 3, 3 actions; {fails}/{len(states)} states fail (max-hazard fallback)"))
    return out


def bench_tracking(tb, calls, warmup, rng):
    from dubins_nav.control import ShadowTracker

    (sp, sdesc), (op, odesc) = tb["shadow"], tb["orbit"]
    buildings = [(30, 0, 20, 20, 60), (-40, 30, 15, 30, 50, 0.3), (10, -50, 25, 15, 70), (-20, -25, 12, 12, 40)]
    tr = ShadowTracker.from_tables(sp, op, buildings)
    states = []
    for _ in range(200):
        T = rng.uniform(-10, 10, 2)
        r, b = rng.uniform(20, 90), rng.uniform(-math.pi, math.pi)
        states.append((np.array([T[0] + r * math.cos(b), T[1] + r * math.sin(b), rng.uniform(-math.pi, math.pi)]), T))
    t, _ = timed(tr, states, max(calls // 2, 50), warmup)
    modes = [tr(*s).mode for s in states]
    return [row("chapter 10 shadow-avoiding tracking (10.27)", len(buildings), f"{sdesc} + {odesc}", t, "", None,
                "buildings; shadows and obstacles computed per call; modes "
                + ", ".join(f"{m} {modes.count(m)}" for m in ("avoid", "orbit", "escape")))]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--calls", type=int, default=2000, help="timed calls per case")
    ap.add_argument("--warmup", type=int, default=50, help="untimed calls first (compile, caches)")
    for name in PAPER:
        ap.add_argument(f"--{name}", help=f"{name} table (default {PAPER[name]}, else a tiny stand-in)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=str(ROOT / "results/bench_latency.csv"))
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tb = tables(args, Path(tmp))
        for fn in (bench_intercept, bench_obstacles, bench_search, bench_tracking):
            rows += fn(tb, args.calls, args.warmup, rng)
    from rich.console import Console
    from rich.table import Table as RichTable

    view = RichTable(title="decision latency per call (us), after warm-up")
    for col in ("case", "N", "median", "p95", "bare median", "ratio", "table", "note"):
        view.add_column(col)
    for r in rows:
        bare = f"{r['baseline_median_us']:.1f}" if not math.isnan(r["baseline_median_us"]) else ""
        ratio = f"{r['ratio_median']:.2f}" if not math.isnan(r["ratio_median"]) else ""
        view.add_row(r["case"], str(r["N"]), f"{r['median_us']:.1f}", f"{r['p95_us']:.1f}", bare, ratio, r["table"],
                     r["note"])
    Console(width=220).print(view)
    from results import write_csv  # bench/results.py: + date, commit, machine

    out = Path(args.out)
    write_csv(rows, out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
