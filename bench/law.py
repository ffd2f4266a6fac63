"""The controllers' numbers and latency, here and at an older commit: the one-step law and lookup
refactor must give the same bits, no slower.

Solves tiny demo tables once, then runs the same seeded decisions with this checkout's code and
with ``--ref``'s (a temporary git worktree, the same virtual environment), alternately, each in its
own process:

- the look-ahead (7.48) of ``sim.kernels`` over 4 reds and 11 candidates, and the one-on-one
  control, nearest and linear (T, H per candidate, the chosen index);
- the composition (8.38) of ``control.composition`` with 400 obstacles (gen, hat of every term);
- the chapter 11 searches (``control.navigation.decide``: bfs, dfs, bfsc, lookahead, max_hazard,
  nearest and linear) with 50 obstacles.

Every output array must be identical (``==``, NaN where NaN); latencies are medians over the
decisions (microseconds), the ratio new / old of the same round (the machine is shared: several
rounds).

    .venv/bin/python bench/law.py --ref 917e3b0 [--rounds 3]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TABLES = {"tailchase": ["grid.r.points=12", "grid.phi.step=30*deg", "grid.alpha.step=30*deg",
                        "model.tail.phi_max=30*deg", "model.tail.alpha_max=30*deg", "model.tail.r_max=0.4",
                        "solver.coarse_levels=0"],
          "waypoint": ["grid.r.points=12", "grid.phi.step=30*deg", "solver.coarse_levels=0"],
          "obstacle": ["grid.r.points=12", "grid.phi.step=30*deg", "solver.coarse_levels=0"],
          "navigation": []}


def _median_us(fn, items, repeat=3):
    per, out = [], []
    for it in items:
        t0 = time.perf_counter()
        for _ in range(repeat):
            res = fn(it)
        per.append((time.perf_counter() - t0) / repeat)
        out.append(res)
    return float(np.median(per)) * 1e6, out


def measure(tables: Path, out: Path) -> None:
    """Run every decision with the code importable as ``dubins_nav`` (PYTHONPATH) into ``out``
    (arrays .npz, latencies .json)."""
    from dubins_nav.control import composition, navigation
    from dubins_nav.control.planar import load_planar_table
    from dubins_nav.control.roles import load_role_table
    from dubins_nav.control import compiled
    rng = np.random.default_rng(7)
    arrays, lat = {}, {}
    tab = compiled.pack(load_role_table(tables / "tailchase.h5", "blue"))
    cand = np.linspace(-0.5, 0.5, 11)
    reds = [np.column_stack([rng.uniform(0.0, 2.5, 4), rng.uniform(-4, 4, 4), rng.uniform(-4, 4, 4)])
            for _ in range(300)]
    for linear in (False, True):
        compiled.lookahead(tab, reds[0], cand, linear)  # compile / load the cache outside the timing
        compiled.one_on_one(tab, reds[0][0], linear)
        lat[f"lookahead_4reds_linear{int(linear)}"], ks = _median_us(
            lambda R: compiled.lookahead(tab, R, cand, linear), reds)
        arrays[f"lookahead_{linear}"] = np.array(ks)
        arrays[f"terms_{linear}"] = np.array([np.concatenate(compiled.terms(tab, R[0], cand, linear)) for R in reds])
        lat[f"one_on_one_linear{int(linear)}"], us = _median_us(lambda R: compiled.one_on_one(tab, R[0], linear), reds)
        arrays[f"one_on_one_{linear}"] = np.array(us)

    wp = load_planar_table(tables / "waypoint.h5")
    obs = load_planar_table(tables / "obstacle.h5")
    u = np.linspace(-0.5, 0.5, 11)
    worlds = [(np.array([rng.uniform(0.0, 6.0), rng.uniform(-4, 4)]),
               np.column_stack([rng.uniform(0.0, 3.0, 400), rng.uniform(-4, 4, 400)])) for _ in range(100)]
    composition.composed_control(u, wp, obs, *worlds[0])

    def compose(world):
        dec, w, o = composition.composed_control(u, wp, obs, *world)
        return np.concatenate([[dec.u], w.gen.ravel(), w.hat.ravel(), o.gen.ravel(), o.hat.ravel()])

    lat["composition_400obstacles"], res = _median_us(compose, worlds)
    arrays["composition"] = np.array(res)

    nav = navigation.load_navigation_table(tables / "navigation.h5", hazard=True)
    acts = np.array([-1.0, 0.0, 1.0])
    scenes = [(float(rng.uniform(0.3, 2.0)), float(rng.uniform(-3, 3)), rng.uniform(0.1, 2.0, 50),
               rng.uniform(-3, 3, 50)) for _ in range(40)]
    for controller in navigation.CONTROLLERS:
        for linear in (False, True):
            navigation.decide(nav, controller, *scenes[0], acts, 1.0, 3, linear)

            def dec(sc):
                d = navigation.decide(nav, controller, *sc, acts, 1.0, 3, linear)
                return [d.u, d.depth, d.failed, d.v_upper, d.v_best, d.nodes, d.obstacle, d.u_search]

            lat[f"search_{controller}_linear{int(linear)}"], res = _median_us(dec, scenes)
            arrays[f"search_{controller}_{linear}"] = np.array(res, dtype=float)
    np.savez(out.with_suffix(".npz"), **arrays)
    out.with_suffix(".json").write_text(json.dumps(lat))


def _run(code: Path, tables: Path, out: Path) -> None:
    env = {**os.environ, "PYTHONPATH": str(code), "NUMBA_NUM_THREADS": os.environ.get("NUMBA_NUM_THREADS", "1")}
    subprocess.run([sys.executable, str(ROOT / "bench/law.py"), "--measure", str(tables), str(out)], cwd=code,
                   env=env, check=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--ref", help="git revision to compare against")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--measure", nargs=2, type=Path, metavar=("TABLES", "OUT"), help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.measure:
        measure(*a.measure)
        return 0
    if not a.ref:
        ap.error("--ref is required")
    tmp = Path(tempfile.mkdtemp(prefix="bench-law-"))
    old = tmp / "code"
    try:
        subprocess.run(["git", "worktree", "add", "--detach", str(old), a.ref], cwd=ROOT, check=True,
                       capture_output=True)
        tables = tmp / "tables"
        tables.mkdir()
        env = {**os.environ, "NUMBA_NUM_THREADS": os.environ.get("NUMBA_NUM_THREADS", "1")}
        for problem, sets in TABLES.items():
            subprocess.run([sys.executable, "-c", "import sys; from dubins_nav.cli.main import run; "
                            "sys.exit(run(sys.argv[1:]))", "solve", problem,
                            str(ROOT / f"configs/demo/{problem}.yaml"), "-o", str(tables / f"{problem}.h5"), "-q"]
                           + [x for s in sets for x in ("--set", s)], cwd=ROOT, env={**env, "PYTHONPATH": str(ROOT)},
                           check=True)
        ratios: dict[str, list[float]] = {}
        same = True
        for rnd in range(a.rounds):
            for name, code in (("old", old), ("new", ROOT)):
                _run(code, tables, tmp / f"{name}{rnd}")
            A, B = np.load(tmp / f"old{rnd}.npz"), np.load(tmp / f"new{rnd}.npz")
            for k in A.files:
                eq = np.array_equal(A[k], B[k], equal_nan=True)
                if rnd == 0:
                    print(f"{k:34s} {'identical' if eq else 'DIFFERENT'} ({A[k].size} numbers)")
                same &= eq
            lo, ln = (json.loads((tmp / f"{n}{rnd}.json").read_text()) for n in ("old", "new"))
            for k in lo:
                ratios.setdefault(k, []).append(ln[k] / lo[k])
            print(f"round {rnd}: " + ", ".join(f"{k} {lo[k]:.1f}->{ln[k]:.1f} us" for k in lo))
        print("latency new/old (median over rounds): "
              + ", ".join(f"{k} {np.median(v):.2f}" for k, v in ratios.items()))
        print("numbers identical" if same else "numbers DIFFERENT")
        return 0 if same else 1
    finally:
        subprocess.run(["git", "worktree", "remove", "--force", str(old)], cwd=ROOT, capture_output=True)
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
