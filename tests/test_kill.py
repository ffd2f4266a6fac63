"""Killing a command (SIGTERM and SIGKILL) during a solve, during the table write and during a
Monte Carlo study: no file under the final name, no process left behind, and whatever a SIGKILL
could not clean is removed by the next command writing the same output."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from conftest import ROOT, TINY

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc (Linux)")

# a solve that keeps sweeping for minutes: the paper's grid, a tolerance just above what float64
# resolves in its values (a lower one is refused up front), plain value iteration with no coarse
# grids, no extrapolation and a large max_sweeps (measured: still sweeping after 30 s)
ENDLESS = ["grid.r.points=100", "grid.phi.step=5*deg", "grid.alpha.step=5*deg", "solver.tol=2e-10",
           "solver.max_sweeps=100000000", "solver.extrapolate=false", "solver.coarse_levels=0",
           "solver.policy_iteration=false"]
# the table write held open once the temporary file is written (before it is synced and
# renamed), so a kill lands inside it
SLOW_WRITE = """
import os, sys, time
os.fsync = lambda fd: time.sleep(60)
from dubins_nav.cli.main import run
sys.exit(run(sys.argv[1:]))
"""


def _sets(items):
    out = []
    for s in items:
        out += ["--set", s]
    return out


def _start(args, code=None, cwd=None):
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    cmd = [sys.executable, "-c", code, *args] if code else [sys.executable, "-m", "dubins_nav.cli.main", *args]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=cwd or ROOT,
                            env=env, start_new_session=True)


def _wait_for(cond, proc, timeout=60.0, what=""):
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if cond():
            return
        assert proc.poll() is None, f"ended before {what}: {proc.communicate()[1][-2000:]}"
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def _alive(pid: int) -> bool:
    """True for a running process (a zombie, dead but not reaped, counts as gone)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state != "Z"


def _children(pid: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            if ppid == pid:
                out.append(int(d.name))
    return out


def _gone(pids, timeout=10.0) -> list[int]:
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        left = [p for p in pids if _alive(p)]
        if not left:
            return []
        time.sleep(0.1)
    return left


def _finish(proc, sig):
    os.kill(proc.pid, sig)
    out, err = proc.communicate(timeout=60)
    return proc.returncode, err


def _solve_args(out: Path, extra=None):
    return ["solve", "inspection", str(ROOT / "configs/demo/inspection.yaml"), "-o", str(out), "-q",
            *_sets(extra or TINY["inspection"])]


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_kill_during_the_solve_leaves_nothing(tmp_path, sig):
    out = tmp_path / "t.h5"
    proc = _start(_solve_args(out, ENDLESS))
    time.sleep(4.0)  # imports, the chain and some sweeps
    assert proc.poll() is None, proc.communicate()[1][-2000:]
    code, err = _finish(proc, sig)
    if sig == signal.SIGTERM:
        assert code == 128 + signal.SIGTERM and "interrupted (SIGTERM); nothing was written" in err, err
        assert "Traceback" not in err
    else:
        assert code == -signal.SIGKILL
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_kill_during_the_table_write_leaves_no_table_and_the_next_solve_cleans_up(tmp_path, sig):
    out = tmp_path / "t.h5"
    proc = _start(_solve_args(out), code=SLOW_WRITE)
    tmp = lambda: [p for p in tmp_path.iterdir() if p.name.startswith(".t.h5.tmp-")]  # noqa: E731
    _wait_for(lambda: tmp(), proc, what="the temporary table")
    code, err = _finish(proc, sig)
    assert not out.exists()
    if sig == signal.SIGTERM:
        assert code == 128 + signal.SIGTERM and "Traceback" not in err, err
        assert list(tmp_path.iterdir()) == []
        return
    assert code == -signal.SIGKILL and [p.name for p in tmp()] == [f".t.h5.tmp-{proc.pid}"]
    again = subprocess.run([sys.executable, "-m", "dubins_nav.cli.main", *_solve_args(out)], capture_output=True,
                           text=True, cwd=ROOT, env=dict(os.environ, NUMBA_NUM_THREADS="1"), timeout=300)
    assert again.returncode == 0, again.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["t.h5"]  # the leftover is gone


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_kill_during_a_study_stops_the_workers_and_leaves_no_folder(tmp_path, tiny_tables, sig):
    out = tmp_path / "study"
    args = ["simulate", "duel", str(ROOT / "configs/ch4_duel_mc.yaml"), "-o", str(out), "-q", "--runs", "2000",
            "--workers", "2", "--set", f"table={tiny_tables['tailchase']}"]
    proc = _start(args)
    staged = lambda: [p for p in tmp_path.iterdir() if p.name.startswith(".study.tmp-")]  # noqa: E731
    _wait_for(lambda: staged() and len(_children(proc.pid)) >= 2, proc, what="the workers")
    time.sleep(1.0)  # the workers busy with runs
    kids = _children(proc.pid)
    assert len(kids) >= 2 and all(_alive(k) for k in kids)
    code, err = _finish(proc, sig)
    assert _gone(kids) == [], "workers (or the resource tracker) outlived the study"
    assert not out.exists()
    if sig == signal.SIGTERM:
        assert code == 128 + signal.SIGTERM and "Traceback" not in err, err
        assert list(tmp_path.iterdir()) == []
        return
    assert code == -signal.SIGKILL and len(staged()) == 1
    again = subprocess.run([sys.executable, "-m", "dubins_nav.cli.main", *args[:-6], "--runs", "2", "--workers", "1",
                            "--set", f"table={tiny_tables['tailchase']}", "--set", "timing.max_time=5"],
                           capture_output=True, text=True, cwd=ROOT, env=dict(os.environ, NUMBA_NUM_THREADS="1"),
                           timeout=300)
    assert again.returncode == 0, again.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["study"]  # the killed study's folder is gone


def test_sigterm_raised_inside_a_callback_that_swallows_exceptions_still_interrupts():
    """A SIGTERM whose handler runs inside a weakref callback (Python prints and drops exceptions
    raised there; matplotlib's drawing runs such callbacks) is sent again and still ends the
    command with exit 128 + SIGTERM, instead of being lost while the command runs on."""
    import weakref

    import typer

    from dubins_nav.cli.common import fail_on_known

    @fail_on_known
    def command():
        class Thing:
            """Anything a weak reference can point at."""

        thing = Thing()
        ref = weakref.ref(thing, lambda _: signal.raise_signal(signal.SIGTERM))  # noqa: F841
        del thing  # the callback runs here, and the handler's exception is dropped
        t0 = time.monotonic()
        while time.monotonic() - t0 < 10:  # the signal sent again interrupts this wait
            time.sleep(0.001)
        return "ran on"

    with pytest.raises(typer.Exit) as exc:
        command()
    assert exc.value.exit_code == 128 + signal.SIGTERM
