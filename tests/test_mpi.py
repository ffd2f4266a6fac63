"""Solves on MPI ranks (dubins_nav/mca/ranks.py): the slabs and their chains in process, then the
real command under ``mpiexec -n 2`` (the ``mpi`` extra, part of the ``test`` extra) against one
process on the demo tables, a rank killed mid-solve, bad input."""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from dubins_nav import config
from dubins_nav.grid import Axis, Grid
from dubins_nav.mca.ranks import ONE, Part, Partition, World, largest_share
from dubins_nav.pipeline import ladder

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
MPIEXEC = BIN / "mpiexec"
needs_mpi = pytest.mark.skipif(not MPIEXEC.exists(), reason="mpiexec not installed (pip install -e .[mpi])")


class _Rank(World):
    """Rank ``rank`` of ``size`` for the partition's arithmetic, no communicator."""

    def __init__(self, rank: int, size: int):
        super().__init__()
        self.rank, self.size = rank, size


def _demo(problem: str, sets=()):
    from dubins_nav import problems

    cfg, _ = config.load(ROOT / f"configs/demo/{problem}.yaml", list(sets), problem=problem)
    return cfg, problems.get(problem)


@pytest.mark.parametrize("problem", ["navigation", "inspection", "obstacle", "tailchase", "tracking", "waypoint"])
def test_a_slabs_chain_is_the_whole_chains_rows(problem):
    """A rank's chain, built on its slab's local grid, has the whole chain's terminal cells,
    terminal values and rates row for row: no problem reads the extent of the grid it is given."""
    cfg, mod = _demo(problem)
    g = mod.grid(cfg)
    build = (lambda gg: mod.role_chain(cfg, gg, "red")) if problem == "tailchase" else (lambda gg: mod.chain(cfg, gg))
    whole = build(g)
    n = g.shape[0]
    lo, hi = n // 3, 2 * n // 3
    part = Part(ONE, g, lo, hi, 1, 1)
    local = build(part.local)
    rows = slice(lo - 1, hi + 1)
    assert local.grid.shape == (hi - lo + 2,) + g.shape[1:]
    np.testing.assert_array_equal(local.terminal, whole.terminal[rows])
    tv = np.broadcast_to(whole.terminal_value, g.shape)[rows]
    np.testing.assert_allclose(np.broadcast_to(local.terminal_value, local.grid.shape)[local.terminal],
                               tv[local.terminal], rtol=1e-12, atol=0)
    # rates[k, u, a]: block cell k of axis a's block; block 0 holds axis 0, its cells the rows'
    for a, b in enumerate(local.block_of_axis):
        k = int(local.block_mod[b])
        if b == 0:
            per_row = k // local.grid.shape[0]
            want = whole.rates[(lo - 1) * per_row:(hi + 1) * per_row, :, a]
        else:
            want = whole.rates[:k, :, a]
        np.testing.assert_allclose(local.rates[:k, :, a], want, rtol=1e-12, atol=1e-300)


def test_every_level_of_a_ranks_slab_covers_its_finer_rows():
    """Cut by coordinate from the finest grid, each coarser level's slab and its halo rows
    bracket the rank's finer own rows (the coarse-to-fine start resamples from them)."""
    cfg, mod = _demo("navigation", ["grid.r_w.points=61", "grid.r_o.points=61", "grid.phi_w.step=10*deg",
                                    "grid.phi_o.step=10*deg"])
    g = mod.grid(cfg)
    levels = ladder(g, 3)
    assert len(levels) == 3
    for size in (2, 3, 5):
        for rank in range(size):
            parts = Partition.of(g, _Rank(rank, size))
            for coarse, fine in zip(levels, levels[1:]):
                assert parts.fits(fine) and parts.fits(coarse)
                f, c = parts.part(fine), parts.part(coarse)
                x_f = f.local.axes[0].coords()[f.below:f.below + f.hi - f.lo]
                x_c = c.local.axes[0].coords()
                assert x_c[0] <= x_f[0] + 1e-12 and x_f[-1] <= x_c[-1] + 1e-12, (size, rank, fine.shape)
            own = [parts.rows(g, k) for k in range(size)]
            assert own[0][0] == 0 and own[-1][1] == g.shape[0]
            assert all(a[1] == b[0] for a, b in zip(own, own[1:]))


def test_the_largest_ranks_share_counts_its_halo_rows():
    grid = Grid((Axis.span("r", 0.0, 1.0, 101), Axis.angle("phi", 8)))
    assert largest_share(grid, 1) == 1.0
    assert math.isclose(largest_share(grid, 2), 52 / 101)   # 50 or 51 rows and one halo row
    assert math.isclose(largest_share(grid, 4), 28 / 101)   # rows 25, 25, 26, 25: 26 and two halo rows


# ---------------------------------------------------------------- under mpiexec

def _run(args, ranks=2, timeout=300, **kw):
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    cmd = ([str(MPIEXEC), "-n", str(ranks)] if ranks else []) + [str(BIN / "dubins-nav"), *args]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, env=env, timeout=timeout, **kw)


@pytest.fixture(scope="module")
def pairs(tmp_path_factory):
    """problem -> (one process's table, 2 ranks' table) of the navigation (4-D, mirror half) and
    inspection (3-D, joined results) demo tables."""
    out = tmp_path_factory.mktemp("mpi")
    made = {}
    if not MPIEXEC.exists():
        return made
    for problem in ("navigation", "inspection"):
        one, two = out / f"{problem}1.h5", out / f"{problem}2.h5"
        for ranks, path in ((0, one), (2, two)):
            r = _run(["solve", problem, f"configs/demo/{problem}.yaml", "-o", str(path), "-q"], ranks=ranks)
            assert r.returncode == 0, r.stderr
        made[problem] = (one, two)
    return made


def _datasets(f: h5py.File):
    return [name for name in f if isinstance(f[name], h5py.Dataset) and f[name].ndim >= 2]


@needs_mpi
@pytest.mark.parametrize("problem", ["navigation", "inspection"])
def test_two_ranks_give_one_processs_table(pairs, problem):
    """Every cell of value, time and hazard within the two tables' stored error estimates (and two
    float32 units of the stored value) of one process's, so within 1e-4 relative too (the ranks'
    sweeps are Jacobi across the slabs: the iterates differ, not the fixed point); controls
    different only at a few cells whose values tie; solver_ranks 2, and each rank's peak memory
    stored."""
    one, two = (h5py.File(p) for p in pairs[problem])
    with one, two:
        assert set(_datasets(one)) == set(_datasets(two))
        err = {n: sum(float(f[n].attrs["solver_error_estimate"]) for f in (one, two)) for n in ("value", "time")}
        err["hazard"] = err["value"] + err["time"]
        for name in ("value", "time", "hazard"):
            a, b = one[name][...].astype(float), two[name][...].astype(float)
            finite = np.isfinite(a)
            np.testing.assert_array_equal(finite, np.isfinite(b))
            # float32 units of what was stored (the hazard: V - T of the stored V and T)
            top = one["value"][...] if name == "hazard" else np.maximum(np.abs(a), np.abs(b))
            units = np.spacing(np.abs(top).astype(np.float32)).astype(float)
            gap = np.abs(a - b)[finite]
            assert np.all(gap <= 2 * err[name] + 2 * units[finite]), (name, gap.max(), err[name])
            assert gap.max() <= 1e-4 * np.abs(a[finite]).max(), name
        ca, cb = one["control"][...], two["control"][...]
        differ = ca != cb
        assert differ.mean() < 0.005
        v = one["value"][...].astype(float)
        assert np.abs(v[differ] - two["value"][...][differ]).max(initial=0.0) <= 1e-4 * np.abs(v).max()
        for name in ("value", "time"):
            attrs = two[name].attrs
            assert int(attrs["solver_ranks"]) == 2 and int(one[name].attrs["solver_ranks"]) == 1
            peaks = np.asarray(attrs["solver_rank_peak_bytes"])
            assert peaks.shape == (2,) and np.all(peaks > 50 * 2**20)
            assert bool(attrs["solver_converged"])


@needs_mpi
def test_two_ranks_tables_open_and_check_like_any_other(pairs):
    r = _run(["tables", "info", str(pairs["navigation"][1]), "--no-config"], ranks=0)
    assert r.returncode == 0, r.stderr
    assert "navigation table" in r.stdout


@needs_mpi
def test_bad_input_on_three_ranks_gives_one_error_line(tmp_path):
    out = tmp_path / "t.h5"
    r = _run(["solve", "navigation", "configs/demo/navigation.yaml", "--set", "solver.tol=-1", "-o", str(out)],
             ranks=3, timeout=60)
    assert r.returncode == 2
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and "solver.tol" in lines[0], r.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == []


@needs_mpi
def test_dry_run_on_two_ranks_prints_each_ranks_memory_and_writes_nothing(tmp_path):
    out = tmp_path / "t.h5"
    r = _run(["solve", "tracking", "configs/ch10_tracking_paper.yaml", "--dry-run", "-o", str(out)], timeout=120)
    assert r.returncode == 0, r.stderr
    line = next(x for x in r.stdout.splitlines() if x.startswith("memory per rank"))
    per_rank = float(line.split("about ")[1].split(" GiB")[0])
    whole = float(next(x for x in r.stdout.splitlines() if x.startswith("memory:")).split("about ")[1].split(" GiB")[0])
    assert per_rank < 0.6 * whole and "of 2 ranks" in line
    assert list(tmp_path.iterdir()) == []


def _descendants(pid: int) -> list[int]:
    out, todo = [], [pid]
    while todo:
        p = todo.pop()
        try:
            kids = Path(f"/proc/{p}/task/{p}/children").read_text().split()
        except OSError:
            kids = []
        out += [int(k) for k in kids]
        todo += [int(k) for k in kids]
    return out


@needs_mpi
def test_a_rank_killed_mid_solve_ends_the_run_and_leaves_nothing(tmp_path):
    """SIGKILL to one rank 3 s into a chapter 11 solve: mpiexec exits non-zero within 60 s, no table
    and no temporary beside it, no process left."""
    out = tmp_path / "t.h5"
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    proc = subprocess.Popen([str(MPIEXEC), "-n", "2", str(BIN / "dubins-nav"), "solve", "navigation",
                             "configs/ch11_navigation.yaml", "-o", str(out), "-q"], cwd=ROOT, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 60
        ranks: list[int] = []
        while time.monotonic() < deadline and len(ranks) < 2:
            time.sleep(0.5)
            ranks = [p for p in _descendants(proc.pid) if "dubins-nav" in Path(f"/proc/{p}/cmdline").read_text(errors="replace")
                     and Path(f"/proc/{p}/comm").read_text().strip() not in ("hydra_pmi_proxy", "mpiexec")] \
                if proc.poll() is None else []
        assert len(ranks) == 2, "the ranks did not start"
        time.sleep(3.0)  # into the solve (it takes minutes)
        assert proc.poll() is None
        everyone = _descendants(proc.pid)
        os.kill(ranks[-1], signal.SIGKILL)
        t0 = time.monotonic()
        code = proc.wait(timeout=60)
        assert code != 0 and time.monotonic() - t0 < 60
    finally:
        if proc.poll() is None:
            proc.kill()
    time.sleep(0.5)
    alive = [p for p in everyone if Path(f"/proc/{p}").exists()
             and Path(f"/proc/{p}/stat").read_text().split()[2] != "Z"]
    assert alive == []
    assert list(tmp_path.iterdir()) == []


def test_launched_by_mpiexec_without_mpi4py_is_refused(tmp_path):
    """A process an MPI launcher started (its environment says 2 processes) that cannot import
    mpi4py would solve the whole table beside the others: refused with one line, exit 2."""
    fake = tmp_path / "fake"
    (fake / "mpi4py").mkdir(parents=True)
    (fake / "mpi4py" / "__init__.py").write_text("raise ImportError('no mpi4py here')\n")
    env = dict(os.environ, PMI_SIZE="2", PMI_RANK="0", PYTHONPATH=str(fake))
    out = tmp_path / "t.h5"
    r = subprocess.run([sys.executable, "-m", "dubins_nav.cli.main", "solve", "navigation",
                        "configs/demo/navigation.yaml", "-o", str(out)], capture_output=True, text=True,
                       cwd=ROOT, env=env, timeout=120)
    assert r.returncode == 2
    assert r.stderr.strip().startswith("error: started by an MPI launcher as one of 2 processes")
    assert not out.exists()


@needs_mpi
def test_a_solve_that_prints_its_estimate_runs_on_two_ranks(tmp_path):
    """Not quiet, the tracking solve prints its estimate first, timed by rank 0 alone (a timing
    solve spread over ranks that do not run it would wait for ever): one estimate line, the
    table written."""
    out = tmp_path / "t.h5"
    r = _run(["solve", "tracking", "configs/demo/tracking.yaml", "-o", str(out)], timeout=120)
    assert r.returncode == 0, r.stderr
    assert out.exists()
    firsts = [line for line in r.stderr.splitlines() if line.startswith("tracking ")]
    assert len(firsts) == 1, r.stderr
    assert "solved on 2 MPI ranks" in r.stdout


@needs_mpi
def test_commands_other_than_solve_are_refused_on_ranks(tmp_path):
    r = _run(["simulate", "duel", "configs/ch4_duel_mc.yaml", "-o", str(tmp_path / "out")], timeout=60)
    assert r.returncode == 2
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: only dubins-nav solve runs on MPI ranks"), r.stderr
    assert list(tmp_path.iterdir()) == []
