"""Solves that cannot give a right table are refused: exit 2, one stderr line ``error: FILE: KEY:
...`` naming the key, and no table written. Grids without a target node, solved values outside the
model's bounds, values float64 cannot resolve to the tolerance, and grids whose memory estimate
does not fit under MemAvailable, the address-space limit or the cgroup limit (the orbit table too).
The commands run in this process (``cli.main.run``) on tiny grids, except the address-space limit,
which needs a process of its own."""

from __future__ import annotations

import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import ROOT, TINY, run_cli

DEMO = ROOT / "configs/demo"
TINY_NAV = ["grid.r_w.points=6", "grid.r_o.points=6", "grid.phi_w.step=60*deg", "grid.phi_o.step=60*deg",
            "solver.coarse_levels=0"]
TINY_TRACK = ["grid.r_T.points=6", "grid.phi_T.points=8", "grid.r_o.points=6", "grid.phi_o.points=8"]


def _refused(capsys, tmp_path: Path, problem: str, config: Path, sets: list[str], *needles: str) -> str:
    """Run ``solve problem config`` with ``sets``; assert exit 2, one ``error: CONFIG: ...`` line
    holding ``needles``, and no table; return the line."""
    out = tmp_path / "out.h5"
    args = ["solve", problem, str(config), "-o", str(out), "-q"]
    for s in sets:
        args += ["--set", s]
    capsys.readouterr()
    code = run_cli(*args)
    cap = capsys.readouterr()
    lines = [ln for ln in cap.err.splitlines() if ln.strip()]
    assert code == 2, (code, cap.err[-2000:])
    assert "Traceback" not in cap.err + cap.out
    assert len(lines) == 1 and lines[0].startswith(f"error: {config}: "), lines
    for word in needles:
        assert word in lines[0], (word, lines[0])
    assert sorted(p.name for p in tmp_path.iterdir()) == [], list(tmp_path.iterdir())
    return lines[0]


# ---------------------------------------------------------------- no target node

# (problem, overrides, key, module whose edge slack is turned negative or None). The waypoint
# and navigation targets are the first r row by construction (R_min = grid.r.lo): no config
# empties them, so their guard is shown by a negative slack that leaves the row outside.
NO_TARGET = [
    ("inspection", TINY["inspection"][:1] + ["grid.phi.step=2*pi/7", "grid.alpha.step=2*pi/7",
                                             "solver.coarse_levels=0"], "grid.phi", None),
    ("tailchase", ["grid.r.points=10", "grid.phi.step=30*deg", "grid.alpha.step=30*deg",
                   "solver.coarse_levels=0"], "grid.r", None),
    ("waypoint", TINY["waypoint"] + ["model.model=wind", "model.sigma_w=0.01"], "grid.r", "waypoint"),
    ("navigation", TINY_NAV, "grid.r_w", "navigation"),
]


@pytest.mark.parametrize("problem, sets, key, module", NO_TARGET, ids=[c[0] for c in NO_TARGET])
def test_no_target_node_is_refused_before_any_sweep(problem, sets, key, module, capsys, tmp_path, monkeypatch):
    import dubins_nav.pipeline as pipeline
    from dubins_nav import problems

    if module is not None:
        monkeypatch.setattr(problems.get(module), "EPS", -1.0)

    def no_sweep(*a, **k):
        raise AssertionError("swept a grid without a target node")

    monkeypatch.setattr(pipeline, "_solve", no_sweep)
    line = _refused(capsys, tmp_path, problem, DEMO / f"{problem}.yaml", sets, f": {key}: no grid node within")
    assert "penalty" in line


# ---------------------------------------------------------------- values outside the bounds

def _spoil(monkeypatch, group: str, cell_value: float):
    """Make the final value (or time) solve of ``pipeline._solve`` return ``cell_value`` in one
    free cell, as a diverged or unconverged solve would."""
    import dataclasses

    import dubins_nav.pipeline as pipeline

    solve = pipeline._solve

    def spoiled(chain_for, grid, solver, improve, V0, policy, tol, cb, time=False, chain=None):
        res = solve(chain_for, grid, solver, improve, V0, policy, tol, cb, time=time, chain=chain)
        if (group == "value") == improve:
            V = res.V.copy()
            free = np.flatnonzero(~chain_for(grid).terminal.ravel())
            V.ravel()[free[len(free) // 2]] = cell_value
            stats = dataclasses.replace(res.stats, converged=False)
            res = dataclasses.replace(res, V=V, stats=stats)
        return res

    monkeypatch.setattr(pipeline, "_solve", spoiled)


@pytest.mark.parametrize("problem, group, cell_value, label", [
    ("obstacle", "value", -5.0, "the value table"),          # below the floor 0
    ("obstacle", "value", 3e4, "the value table"),           # above M = 1e4 (no running cost)
    ("waypoint", "time", -1.0, "the time table"),            # a negative expected time
    ("inspection", "value", np.nan, "not finite"),
    ("inspection", "time", 1e6, "hazard = value - time"),    # a negative hazard
])
def test_values_outside_the_model_bounds_are_not_written(problem, group, cell_value, label, capsys, tmp_path,
                                                         monkeypatch):
    _spoil(monkeypatch, group, cell_value)
    sets = TINY[problem] + (["model.model=wind", "model.sigma_w=0.01"] if problem == "waypoint" else [])
    _refused(capsys, tmp_path, problem, DEMO / f"{problem}.yaml", sets, ": solver: ", label, "not converged")


def test_discounted_values_above_the_ceiling_are_not_written(capsys, tmp_path, monkeypatch):
    _spoil(monkeypatch, "value", 1e9)
    _refused(capsys, tmp_path, "tracking", DEMO / "tracking.yaml", TINY_TRACK, ": solver: ", "the value table")


def test_the_chain_ceiling_bounds_a_discounted_solve():
    """The bound that the check uses is finite and above the solved values."""
    from dubins_nav import config
    from dubins_nav.mca import optimal_value
    from dubins_nav.problems import tracking

    cfg, _ = config.load(DEMO / "tracking.yaml", ["table=orbit"])
    g = tracking.grid(cfg)
    ch = tracking.chain(cfg, g)
    res = optimal_value(ch, 1e-6, 100_000, V0=0.0, method="line", stop="error")
    assert res.V.max() <= ch.value_ceiling < np.inf
    assert ch.value_floor == 0.0


# ---------------------------------------------------------------- units float64 cannot resolve

@pytest.mark.parametrize("problem, sets, key", [
    ("tracking", ["table=orbit", "model.unit=1e-15"], "model.unit"),   # values ~1.6e34
    ("obstacle", ["model.model=safe", "model.penalty=1e9"], "model.penalty"),
    ("navigation", TINY_NAV + ["model.penalty=1e12"], "model.penalty"),
])
def test_values_float64_cannot_resolve_to_tol_are_refused(problem, sets, key, capsys, tmp_path, monkeypatch):
    import dubins_nav.pipeline as pipeline

    monkeypatch.setattr(pipeline, "_solve", lambda *a, **k: pytest.fail("swept an unresolvable problem"))
    if problem != "tracking":
        sets = TINY.get(problem, []) + sets
    _refused(capsys, tmp_path, problem, DEMO / f"{problem}.yaml", sets, f": {key}: the values reach about",
             "solver.tol")


# ---------------------------------------------------------------- memory

def test_orbit_table_estimate_refuses_a_huge_grid_at_once(capsys, tmp_path):
    t0 = time.perf_counter()
    _refused(capsys, tmp_path, "tracking", ROOT / "configs/ch10_tracking.yaml",
             ["table=orbit", "grid.r_T.points=20000000"], ": grid: ", "20000000x72", "GiB")
    assert time.perf_counter() - t0 < 1.0


def test_available_bytes_is_the_smallest_limit(monkeypatch):
    from dubins_nav.mca import chain

    monkeypatch.setattr(chain, "meminfo_available", lambda: 8 << 30)
    monkeypatch.setattr(chain, "address_space_left", lambda: 3 << 30)
    monkeypatch.setattr(chain, "cgroup_left", lambda: None)
    assert chain.available_bytes() == 3 << 30
    monkeypatch.setattr(chain, "cgroup_left", lambda: 1 << 30)
    assert chain.available_bytes() == 1 << 30
    for reader in ("meminfo_available", "address_space_left", "cgroup_left"):
        monkeypatch.setattr(chain, reader, lambda: None)
    assert chain.available_bytes() > 0  # half the physical memory


@pytest.mark.parametrize("files, left", [
    ({"/sys/fs/cgroup/memory.max": "max", "/sys/fs/cgroup/memory.current": "5"}, None),
    ({"/sys/fs/cgroup/memory.max": "1000", "/sys/fs/cgroup/memory.current": "400"}, 600),
    ({"/sys/fs/cgroup/memory/memory.limit_in_bytes": "9223372036854771712",
      "/sys/fs/cgroup/memory/memory.usage_in_bytes": "5"}, None),
    ({"/sys/fs/cgroup/memory/memory.limit_in_bytes": "2000",
      "/sys/fs/cgroup/memory/memory.usage_in_bytes": "2500"}, 0),
])
def test_cgroup_reader_v2_and_v1(files, left, monkeypatch):
    from dubins_nav.mca import chain

    monkeypatch.setattr(chain, "_read_int", lambda path: int(files[path]) if files.get(path, "").isdigit() else None)
    assert chain.cgroup_left() == left


def test_address_space_reader_counts_what_is_mapped(monkeypatch):
    from dubins_nav.mca import chain

    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    if soft == resource.RLIM_INFINITY:
        assert chain.address_space_left() is None
    monkeypatch.setattr(resource, "getrlimit", lambda which: (1 << 50, hard))
    assert 0 < chain.address_space_left() < 1 << 50


@pytest.mark.parametrize("reader, name", [("cgroup_left", "the cgroup limit"),
                                          ("address_space_left", "the address-space limit (ulimit -v)")])
def test_a_small_limit_refuses_the_solve_and_is_named(reader, name, capsys, tmp_path, monkeypatch):
    from dubins_nav.mca import chain

    monkeypatch.setattr(chain, reader, lambda: 1 << 20)
    _refused(capsys, tmp_path, "navigation", DEMO / "navigation.yaml", TINY_NAV, ": grid: ", "GiB", name)


def test_address_space_limit_refuses_in_a_real_process(tmp_path):
    out = tmp_path / "x.h5"
    limit = 2_000_000 * 1024  # ulimit -v 2000000

    def cap():
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    # BiCGSTAB's vectors make the paper grid's estimate about 2.4 GiB, above the limit
    p = subprocess.run([sys.executable, "-m", "dubins_nav.cli.main", "solve", "navigation",
                        str(ROOT / "configs/ch11_navigation.yaml"), "-o", str(out), "-q", "--set", "solver.krylov=true"],
                       capture_output=True, text=True, cwd=ROOT, preexec_fn=cap, timeout=120,
                       env=dict(os.environ, NUMBA_NUM_THREADS="1"))
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert p.returncode == 2, p.stderr[-2000:]
    assert len(lines) == 1 and lines[0].startswith("error: ") and ": grid: " in lines[0], lines
    assert "the address-space limit (ulimit -v)" in lines[0]
    assert not out.exists() and list(tmp_path.iterdir()) == []
