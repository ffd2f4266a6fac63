"""``dubins-nav solve PROBLEM CONFIG --dry-run``: the grid, cells, controls, memory and time
estimates of every problem's solve, printed without solving and without writing anything (no
table, no ``tables/`` folder, no stale temporary removed), and the solve's own refusals (memory, a
target set with no node, values float64 cannot resolve) as its one ``error:`` line with exit 2.
In this process (``cli.main.run``) but for one case through the real entry point."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from conftest import ROOT, TINY, run_cli

DEMO = ROOT / "configs/demo"


def _problem(path: Path) -> str | None:
    """The ``problem:`` a config solves (None for a scenario config)."""
    data = yaml.safe_load(path.read_text())
    return data.get("problem") if isinstance(data, dict) else None


CONFIGS = [(p, path) for path in sorted(DEMO.glob("*.yaml")) + sorted((ROOT / "configs").glob("*.yaml"))
           if (p := _problem(path))]


def _dry_run(capsys, cwd: Path, problem: str, config: Path, *args: str):
    """(exit code, stdout, stderr lines) of ``solve problem config --dry-run args`` run in ``cwd``."""
    capsys.readouterr()
    here = os.getcwd()
    os.chdir(cwd)
    try:
        code = run_cli("solve", problem, str(config), "--dry-run", *args)
    finally:
        os.chdir(here)
    cap = capsys.readouterr()
    return code, cap.out, [ln for ln in cap.err.splitlines() if ln.strip()]


def _listing(folder: Path) -> list[tuple[str, int]]:
    return sorted((str(p.relative_to(folder)), p.stat().st_mtime_ns) for p in folder.rglob("*"))


def test_every_problem_describes_its_solves():
    from dubins_nav.problems import PROBLEMS

    for name in PROBLEMS:
        p = PROBLEMS.get(name)
        assert p.work is not None and p.refuse_unsolvable is not None, name


def test_the_configs_cover_every_problem():
    from dubins_nav.problems import PROBLEMS

    assert {p for p, _ in CONFIGS} == set(PROBLEMS)


@pytest.mark.parametrize("problem, config", CONFIGS, ids=[c.relative_to(ROOT).as_posix() for _, c in CONFIGS])
def test_dry_run_prints_the_estimate_and_writes_nothing(problem, config, capsys, tmp_path):
    before = _listing(tmp_path)
    code, out, err = _dry_run(capsys, tmp_path, problem, config)
    assert "Traceback" not in out + "\n".join(err)
    assert _listing(tmp_path) == before == []  # no table, no tables/ folder
    assert f"dry run: {problem} {config}" in out and "cells" in out and "GiB" in out
    assert f"output: tables/{config.stem}.h5 (does not exist" in out
    if code == 2:  # a shipped config is refused only for memory (the paper's grids on a small machine)
        assert len(err) == 1 and err[0].startswith(f"error: {config}: grid: ") and "GiB" in err[0], err
        assert "does not fit" in out
    else:
        assert code == 0 and err == [], err
        assert "memory: about" in out and "fits" in out
    assert "time: about" in out, out  # timed on a smaller grid of the same problem


def test_paper_tracking_grid_is_inspected_at_once(capsys, tmp_path):
    """907 M cells: nothing grid-sized is allocated; only the small timed grids are solved."""
    _dry_run(capsys, tmp_path, "tracking", DEMO / "tracking.yaml")  # the kernels compiled or loaded
    config = ROOT / "configs/ch10_tracking_paper.yaml"
    t0 = time.perf_counter()
    code, out, err = _dry_run(capsys, tmp_path, "tracking", config)
    assert time.perf_counter() - t0 < 15.0
    assert "r_T 200 x phi_T 360 x r_o 100 x phi_o 126: 907,200,000 cells" in out
    assert "solved on its mirror half 200x181x100x126" in out and "controls: 3" in out
    assert "memory: about " in out and " GiB at the peak" in out
    assert "the discount's bound" in out and "time: about " in out
    assert code in (0, 2) and _listing(tmp_path) == []
    if code == 2:
        assert len(err) == 1 and "GiB" in err[0] and "Traceback" not in err[0]


def test_a_grid_too_large_is_the_solves_error_and_nothing_else(capsys, tmp_path):
    config = DEMO / "inspection.yaml"
    huge = ["--set", "grid.r.points=20000", "--set", "grid.alpha.step=0.25*deg"]
    code, out, err = _dry_run(capsys, tmp_path, "inspection", config, *huge)
    assert code == 2 and len(err) == 1, err
    assert err[0].startswith(f"error: {config}: grid: grid 20000x36x1440 (1,036,800,000 cells) needs about")
    assert "GiB" in err[0] and "Traceback" not in out
    assert "does not fit" in out and _listing(tmp_path) == []
    capsys.readouterr()
    assert run_cli("solve", "inspection", str(config), "-o", str(tmp_path / "x.h5"), "-q", *huge) == 2
    solve = capsys.readouterr().err.strip()
    assert solve.split(", but only")[0] == err[0].split(", but only")[0]  # the available memory moves


NO_NODE = [  # (problem, config, overrides, the key the error names): refused before any sweep
    ("inspection", DEMO / "inspection.yaml", TINY["inspection"][:1] + ["grid.phi.step=2*pi/7",
                                                                      "grid.alpha.step=2*pi/7"], "grid.phi"),
    ("tailchase", DEMO / "tailchase.yaml", ["grid.r.points=10", "grid.phi.step=30*deg", "grid.alpha.step=30*deg"],
     "grid.r"),
    ("tracking", DEMO / "tracking.yaml", ["table=orbit", "model.unit=1e-15"], "model.unit"),
    ("obstacle", DEMO / "obstacle.yaml", ["model.model=safe", "model.penalty=1e9"], "model.penalty"),
]


@pytest.mark.parametrize("problem, config, sets, key", NO_NODE, ids=[c[0] for c in NO_NODE])
def test_the_solves_refusals_are_the_same_line(problem, config, sets, key, capsys, tmp_path):
    args = [a for s in sets for a in ("--set", s)]
    code, out, err = _dry_run(capsys, tmp_path, problem, config, *args)
    assert code == 2 and len(err) == 1 and err[0].startswith(f"error: {config}: {key}: "), err
    assert "dry run" in out and _listing(tmp_path) == []
    capsys.readouterr()
    assert run_cli("solve", problem, str(config), "-o", str(tmp_path / "x.h5"), "-q", *args) == 2
    assert capsys.readouterr().err.strip() == err[0]
    assert _listing(tmp_path) == []


def test_an_existing_output_is_reported_not_touched(capsys, tmp_path):
    mine = tmp_path / "mine.h5"
    mine.write_text("not a table")
    stale = tmp_path / ".mine.h5.tmp-999999999"  # a temporary of a process long gone
    stale.write_text("x")
    before = _listing(tmp_path)
    code, out, err = _dry_run(capsys, tmp_path, "obstacle", DEMO / "obstacle.yaml", "-o", str(mine))
    assert code == 0 and err == []
    assert f"output: {mine} (exists, not a table dubins-nav wrote: the solve would refuse it without --force)" in out
    assert _listing(tmp_path) == before and mine.read_text() == "not a table"


def test_dry_run_through_the_real_entry_point(tmp_path):
    """The console script: exit 2, the one error line, no traceback, nothing written."""
    script = Path(sys.executable).with_name("dubins-nav")
    argv = [str(script)] if script.exists() else [sys.executable, "-m", "dubins_nav.cli.main"]
    env = dict(os.environ, NUMBA_NUM_THREADS=os.environ.get("NUMBA_NUM_THREADS", "2"))
    config = DEMO / "navigation.yaml"
    p = subprocess.run([*argv, "solve", "navigation", str(config), "--dry-run", "--set", "grid.r_w.points=2000000"],
                       capture_output=True, text=True, cwd=tmp_path, env=env, timeout=300)
    err = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert p.returncode == 2 and len(err) == 1, p.stderr
    assert err[0].startswith(f"error: {config}: grid: grid 2000000x18x16x18") and "GiB" in err[0]
    assert "Traceback" not in p.stdout + p.stderr and "does not fit" in p.stdout
    assert _listing(tmp_path) == []


def test_solves_that_outrun_the_timing_give_the_sweep_alone(capsys, tmp_path, monkeypatch):
    from dubins_nav.problems import estimate

    monkeypatch.setattr(estimate, "TIMING_SECONDS", 1e-9)  # every timed solve stops at its first sweep
    code, out, err = _dry_run(capsys, tmp_path, "inspection", DEMO / "inspection.yaml")
    assert code == 0 and err == []
    time_line = next(ln for ln in out.splitlines() if ln.startswith("time: "))
    assert time_line.startswith("time: not estimated: its solves on ") and " a sweep, timed on " in time_line
    assert time_line.endswith("at most 200,000 a solve, solver.max_sweeps")
