"""``dubins-nav tables check``: Monte Carlo of the continuous closed loop against a table's P and T
(dubins_nav/closed_loop.py, dubins_nav/table_check.py, docs/checks.md)."""

from __future__ import annotations

import csv
import math

import numpy as np
import pytest

from conftest import ROOT


def _csv(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


@pytest.fixture(scope="module")
def checked(nav_table, tmp_path_factory, cli_here_module):
    _, _, table = nav_table
    out = tmp_path_factory.mktemp("check") / "demo"
    res = cli_here_module("tables", "check", str(table), "-o", str(out), "--starts", "5", "--runs", "60",
                          "--seed", "3")
    return table, out, res


@pytest.fixture(scope="module")
def cli_here_module():
    """The command line in this process (exit code, stdout and stderr), for a module fixture."""
    import contextlib
    import io
    import os
    import subprocess

    from conftest import run_cli

    def call(*args):
        out, err = io.StringIO(), io.StringIO()
        here = os.getcwd()
        os.chdir(ROOT)
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                code = run_cli(*args)
        finally:
            os.chdir(here)
        return subprocess.CompletedProcess(list(args), code, out.getvalue(), err.getvalue())
    return call


def test_check_writes_the_csv_and_png_with_the_tables_values_at_the_starts(checked):
    from dubins_nav.plots.output import is_figure
    from dubins_nav.tables import Table

    table, out, res = checked
    assert res.returncode == 0, res.stderr
    assert (out / "check.csv").exists() and is_figure(out / "check.png") and (out / "run.json").exists()
    assert "starts inside the 95% Wilson interval" in res.stdout and "P: " in res.stdout and "T: " in res.stdout
    rows = _csv(out / "check.csv")
    assert len(rows) == 5
    t = Table(table)
    P, T = t.array("probability"), t.array("time")
    for r in rows:
        x = np.array([float(r[k]) for k in t.grid.names])
        idx = t.grid.nearest(x)  # the chosen starts are grid nodes
        assert np.allclose(x, [a.coords()[i] for a, i in zip(t.grid.axes, idx)], atol=1e-7)
        assert float(r["P_table"]) == pytest.approx(float(P[idx]), rel=1e-7, abs=1e-12)
        assert float(r["T_table"]) == pytest.approx(float(T[idx]), rel=1e-7)
        assert 0.05 < float(r["P_table"]) < 0.95  # where the table is uncertain
        lo, p, hi = float(r["P_lo"]), float(r["P_sim"]), float(r["P_hi"])
        assert 0 <= lo <= p <= hi <= 1 and int(r["runs"]) == 60
        assert float(r["T_lo"]) <= float(r["T_sim"]) <= float(r["T_hi"])
        assert int(r["collision"]) + int(r["reached"]) + int(r["unfinished"]) == 60
        assert int(r["P_inside"]) == int(lo - 1e-12 <= float(r["P_table"]) <= hi + 1e-12)


def test_same_seed_gives_the_same_csv_and_another_seed_does_not(checked, cli_here_module, tmp_path):
    table, out, _ = checked
    again = tmp_path / "again"
    res = cli_here_module("tables", "check", str(table), "-o", str(again), "--starts", "5", "--runs", "60",
                          "--seed", "3")
    assert res.returncode == 0, res.stderr
    assert (again / "check.csv").read_bytes() == (out / "check.csv").read_bytes()
    other = tmp_path / "other"
    assert cli_here_module("tables", "check", str(table), "-o", str(other), "--starts", "5", "--runs", "60",
                           "--seed", "4").returncode == 0
    assert (other / "check.csv").read_bytes() != (out / "check.csv").read_bytes()


def test_workers_give_the_same_paths(nav_table):
    from dubins_nav import closed_loop as cl

    _, _, table = nav_table
    study = cl.Study(str(table), ((1.0, 0.5, 0.5, 0.2), (1.3, -2.0, 0.4, 1.0)), 6)
    a = cl.simulate(study, 11, workers=1)
    b = cl.simulate(study, 11, workers=2)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_without_noise_the_paths_are_dubins_paths(nav_table):
    """sigma = 0: every path is the same deterministic flight. The obstacle far behind (2 m, dead
    astern): P = 0 exactly and T the closed-form time-optimal Dubins time to the waypoint disc
    (``dubins.entry_time``), never less than it by more than a step, and at most 3% + dt above it
    (the 20-degree grid's nearest-cell control: measured 0-1.5%); dead ahead it is (r_w - R_min)/v
    to the step. The obstacle 0.12 m dead ahead (turning radius 0.1, d = 0.1): P = 1 exactly."""
    from dubins_nav import table_check
    from dubins_nav.problems.dubins import entry_time

    cfg, _, table = nav_table
    m, R, dt = cfg.model, cfg.grid.r_w.lo, 0.01
    far = [(rw, pw, 2.0, math.pi - 0.01) for rw in (0.6, 1.0, 1.9) for pw in (0.0, 0.35, -0.7, 1.4)]
    hit = [(1.0, 0.0, 0.12, 0.0), (1.5, 0.3, 0.115, 0.05)]
    _, checks = table_check.run_check(table, far + hit, 0, 4, seed=1, dt=dt, max_time=60.0, sigma=0.0)
    for start, c in zip(far, checks):
        assert c.collisions == 0 and c.p_sim == 0.0 and c.p_lo == 0.0 and c.unfinished == 0, start
        assert c.t_lo == c.t_sim == c.t_hi  # one flight, four times
        best = float(entry_time(start[0], start[1], m.v, m.u_max, R))
        assert best - dt - 1e-9 <= c.t_sim <= 1.03 * best + dt, (start, c.t_sim, best)
        if start[1] == 0.0:
            assert c.t_sim == pytest.approx((start[0] - R) / m.v, abs=dt + 1e-9)
    for start, c in zip(hit, checks[len(far):]):
        assert c.collisions == c.runs and c.p_sim == 1.0 and c.p_hi == 1.0, start


def _numpy_closed_loop(loop, start, runs, dt, max_time, rng):
    """The same closed loop written plainly (numpy, all paths at once, ``kinematics.arc_step``,
    ``Grid.nearest``), with its own random stream: (collided (runs,), time (runs,))."""
    from dubins_nav.kinematics import arc_step, wrap

    rw, pw, ro, po = start
    X = np.zeros((runs, 3))
    W = np.array([rw * math.cos(pw), rw * math.sin(pw)])
    O = np.tile([ro * math.cos(po), ro * math.sin(po)], (runs, 1))
    live, hit, T = np.ones(runs, bool), np.zeros(runs, bool), np.full(runs, max_time)
    C = loop.control.reshape(loop.grid.shape)
    for k in range(int(round(max_time / dt))):
        idx = np.flatnonzero(live)
        if not len(idx):
            break
        x = X[idx]
        dW, dO = W - x[:, :2], O[idx] - x[:, :2]
        state = np.column_stack([np.hypot(dW[:, 0], dW[:, 1]), wrap(np.arctan2(dW[:, 1], dW[:, 0]) - x[:, 2]),
                                 np.hypot(dO[:, 0], dO[:, 1]), wrap(np.arctan2(dO[:, 1], dO[:, 0]) - x[:, 2])])
        u = C[loop.grid.nearest(np.maximum(state, loop.floor))]
        X[idx] = np.column_stack(arc_step(x[:, 0], x[:, 1], x[:, 2], loop.v, u, dt))
        O[idx] += loop.sigma * math.sqrt(dt) * rng.standard_normal((len(idx), 2))
        coll = np.hypot(O[idx, 0] - X[idx, 0], O[idx, 1] - X[idx, 1]) <= loop.d
        done = coll | (np.hypot(W[0] - X[idx, 0], W[1] - X[idx, 1]) <= loop.r_min)
        hit[idx[coll]] = True
        T[idx[done]] = (k + 1) * dt
        live[idx[done]] = False
    return hit, T


def test_the_kernel_agrees_with_a_plain_numpy_closed_loop(nav_table):
    """The compiled paths against an independent numpy implementation with another random
    stream, from a start where collisions are common: P and mean T within 4.5 combined
    standard errors."""
    from dubins_nav import closed_loop as cl
    from dubins_nav import table_check

    _, _, table = nav_table
    loop = cl.load(table)
    start, runs, dt = (1.0, 3.14, 0.2, 0.0), 400, 0.02
    _, (c,) = table_check.run_check(table, [start], 0, runs, seed=5, dt=dt, max_time=60.0)
    hit, t = _numpy_closed_loop(loop, start, runs, dt, 60.0, np.random.default_rng(99))
    p_ref = hit.mean()
    assert 0.1 < p_ref < 0.9
    se = math.sqrt(max(p_ref * (1 - p_ref), 1e-4) / runs * 2)
    assert abs(c.p_sim - p_ref) < 4.5 * se, (c.p_sim, p_ref, se)
    se_t = math.sqrt(2 * t.var(ddof=1) / runs)
    assert abs(c.t_sim - t.mean()) < 4.5 * se_t, (c.t_sim, t.mean(), se_t)
    assert c.p_lo <= c.p_sim <= c.p_hi


def test_obstacle_table_is_checked(tiny_tables, cli_here, tmp_path):
    out = tmp_path / "obstacle"
    res = cli_here("tables", "check", str(tiny_tables["obstacle"]), "-o", str(out), "--starts", "3", "--runs", "30")
    assert res.returncode == 0, res.stderr
    rows = _csv(out / "check.csv")
    assert len(rows) == 3 and {"r", "phi", "P_table", "P_sim", "T_table", "T_sim", "escaped"} <= set(rows[0])


def test_given_starts_replace_the_chosen_ones(nav_table, cli_here, tmp_path):
    _, _, table = nav_table
    out = tmp_path / "given"
    res = cli_here("tables", "check", str(table), "-o", str(out), "--runs", "10", "--start", "1.0,30deg,0.5,-10deg",
                   "--start", "1.2,0.5,0.6,2.0")
    assert res.returncode == 0, res.stderr
    rows = _csv(out / "check.csv")
    assert [float(r["phi_w"]) for r in rows] == pytest.approx([math.radians(30), 0.5])


def test_a_tracking_table_is_refused(tracking_tables, cli_here, tmp_path):
    out = tmp_path / "tracking"
    res = cli_here("tables", "check", str(tracking_tables[1]), "-o", str(out))
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and "tracking" in lines[0]
    assert not out.exists()


@pytest.mark.parametrize("args, needle", [
    (["--runs", "0"], "--runs 0"), (["--starts", "0"], "--starts 0"), (["--dt", "0"], "--dt"),
    (["--start", "1,2,3"], "expected 4 numbers"), (["--start", "1,x,0.5,0"], "not a number"),
    (["--start", "-1,0,0.5,0"], "distance > 0"), (["--workers", "0"], "--workers 0")])
def test_bad_numbers_are_refused_with_no_output(nav_table, cli_here, tmp_path, args, needle):
    _, _, table = nav_table
    out = tmp_path / "bad"
    res = cli_here("tables", "check", str(table), "-o", str(out), *args)
    assert res.returncode == 2, res.stdout
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and needle in lines[0], lines
    assert not out.exists()


def test_a_missing_table_is_refused(cli_here, tmp_path):
    res = cli_here("tables", "check", str(tmp_path / "none.h5"), "-o", str(tmp_path / "out"))
    assert res.returncode == 2 and res.stderr.startswith("error:") and "no such table" in res.stderr
    assert not (tmp_path / "out").exists()


def test_the_output_rule(nav_table, cli_here, tmp_path):
    _, _, table = nav_table
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    args = ["tables", "check", str(table), "--runs", "5", "--starts", "2"]
    res = cli_here(*args, "-o", str(mine))
    assert res.returncode == 2 and "--force" in res.stderr
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]
    assert cli_here(*args, "-o", str(mine), "--force").returncode == 0
    assert (mine / "notes.txt").read_text() == "mine" and (mine / "check.csv").exists()
    ours = tmp_path / "ours"
    assert cli_here(*args, "-o", str(ours)).returncode == 0
    assert cli_here(*args, "-o", str(ours), "--seed", "2").returncode == 0  # its own folder: replaced
    assert sorted(p.name for p in ours.iterdir()) == ["check.csv", "check.png", "run.json"]
    res = cli_here(*args, "-o", str(table.parent))  # the folder holding the input
    assert res.returncode == 2


# ---------------------------------------------------------------- inspection (chapters 6/9)

def test_an_inspection_table_is_checked_and_the_same_seed_gives_the_same_csv(tiny_tables, cli_here, tmp_path):
    """The tiny demo inspection table: the CSV has the (r, phi, alpha) starts, P = H / M of the
    table at each (a grid node), the simulated P of ending in the penalty set, and the counts of
    both ends; the same seed writes the same CSV byte for byte."""
    from dubins_nav.tables import Table

    table = tiny_tables["inspection"]
    args = ["tables", "check", str(table), "--starts", "3", "--runs", "30", "--seed", "2"]
    res = cli_here(*args, "-o", str(tmp_path / "a"))
    assert res.returncode == 0, res.stderr
    assert "inspection" in res.stdout and "P: " in res.stdout
    rows = _csv(tmp_path / "a" / "check.csv")
    assert len(rows) == 3
    assert {"r", "phi", "alpha", "P_table", "P_sim", "T_table", "T_sim", "penalty", "reached"} <= set(rows[0])
    assert "collision" not in rows[0]
    t = Table(table)
    H, T, M = t.array("hazard"), t.array("time"), float(t.config.model.penalty)
    for r in rows:
        idx = t.grid.nearest(np.array([float(r[k]) for k in ("r", "phi", "alpha")]))
        assert float(r["P_table"]) == pytest.approx(float(H[idx]) / M, rel=1e-6, abs=1e-12)
        assert float(r["T_table"]) == pytest.approx(float(T[idx]), rel=1e-6)
        assert int(r["penalty"]) + int(r["reached"]) + int(r["unfinished"]) == 30
        assert float(r["P_sim"]) == pytest.approx(int(r["penalty"]) / 30)
    assert cli_here(*args, "-o", str(tmp_path / "b")).returncode == 0
    assert (tmp_path / "b" / "check.csv").read_bytes() == (tmp_path / "a" / "check.csv").read_bytes()


def test_inspection_without_noise_straight_behind_reaches_the_tail_in_the_closed_form_time(tiny_tables):
    """sigma_R = 0, blue straight behind red (phi = alpha = 0) at r: both fly straight, blue closes
    at v_B - v_R and enters the tail sector at r = r_max: P = 0 exactly, every path reaches the
    tail, T = (r - r_max) / (v_B - v_R) to within two steps (the step that crosses r_max and the
    rounding of the step count). The table's T (its noisy chain) is larger than that."""
    from dubins_nav import closed_loop as cl
    from dubins_nav import table_check
    from dubins_nav.tables import Table

    table = tiny_tables["inspection"]
    m = Table(table).config.model
    dt = 0.01
    starts = [(r, 0.0, 0.0) for r in (0.3, 0.5, 1.2, 1.9)]
    loop, checks = table_check.run_check(table, starts, 0, 3, seed=1, dt=dt, max_time=120.0, sigma=0.0)
    assert loop.mode == cl.INSPECTION
    for start, c in zip(starts, checks):
        assert c.collisions == 0 and c.p_sim == 0.0 and c.p_lo == 0.0 and c.unfinished == 0, start
        assert c.ended == {"penalty": 0, "reached": 3}
        assert c.t_lo == c.t_sim == c.t_hi
        closed = (start[0] - m.tail.r_max) / (m.v_blue - m.v_red)
        assert abs(c.t_sim - closed) <= 2 * dt + 1e-9, (start, c.t_sim, closed)
        assert c.t_table >= closed


def test_inspection_head_on_inside_the_penalty_radius_ends_in_the_penalty_set(tiny_tables):
    """A start already within r_max but facing red (alpha = pi) is in P at once: P = 1, T = 0;
    and one just outside, head-on, ends in P within a few steps."""
    from dubins_nav import table_check

    table = tiny_tables["inspection"]
    _, checks = table_check.run_check(table, [(0.04, 0.0, math.pi - 1e-9), (0.06, 0.0, -math.pi)], 0, 2,
                                      seed=1, dt=0.01, max_time=10.0, sigma=0.0)
    assert checks[0].p_sim == 1.0 and checks[0].t_sim == 0.0
    assert checks[1].p_sim == 1.0 and 0.0 < checks[1].t_sim <= 0.2


def _numpy_inspection_loop(loop, start, runs, dt, max_time, rng):
    """The inspection closed loop written plainly (numpy, all paths at once, ``kinematics``'s
    ``arc_step``, ``heading_noise`` and ``relative_state``, ``Grid.nearest``, the sets of
    ``problems.relative.in_sector`` with no slack), its own random stream: (penalty (runs,), time)."""
    from dubins_nav.kinematics import arc_step, heading_noise, place, relative_state
    from dubins_nav.problems.relative import in_sector

    v_red, lo, hi, pm, am, _ = loop.rel
    B = np.zeros((runs, 3))
    R = np.tile(place(np.zeros(3), *start), (runs, 1))
    live, pen, T = np.ones(runs, bool), np.zeros(runs, bool), np.full(runs, max_time)
    C = loop.control.reshape(loop.grid.shape)
    for k in range(int(round(max_time / dt))):
        idx = np.flatnonzero(live)
        if not len(idx):
            break
        state = relative_state(B[idx], R[idx])
        u = C[loop.grid.nearest(np.maximum(state, loop.floor))]
        B[idx] = np.column_stack(arc_step(B[idx, 0], B[idx, 1], B[idx, 2], loop.v, u, dt))
        R[idx] = np.column_stack(arc_step(R[idx, 0], R[idx, 1], R[idx, 2], v_red, 0.0, dt))
        R[idx, 2] = heading_noise(R[idx, 2], loop.sigma, dt, rng)
        r, phi, alpha = relative_state(B[idx], R[idx]).T
        tail = in_sector(r, phi, alpha, lo, hi, pm, am, 0.0)
        p = (r <= hi) & ~tail
        done = tail | p
        pen[idx[p]] = True
        T[idx[done]] = (k + 1) * dt
        live[idx[done]] = False
    return pen, T


@pytest.fixture(scope="module")
def small_inspection_table(tmp_path_factory):
    """The demo inspection table on conftest's SMALL_INSPECTION grid (24 x 24 x 24, r to 1.2,
    15-degree angles, tail 15 x 30 degrees; about a second): fine enough that most paths end."""
    from conftest import SMALL_INSPECTION, run_cli

    path = tmp_path_factory.mktemp("inspection") / "small_inspection.h5"
    sets = [s for s in SMALL_INSPECTION if not s.startswith("solver.tol")]
    args = ["solve", "inspection", ROOT / "configs/demo/inspection.yaml", "-o", path, "-q"]
    for s in sets:
        args += ["--set", s]
    assert run_cli(*args) == 0
    return path


def test_the_inspection_kernel_agrees_with_a_plain_numpy_closed_loop(small_inspection_table):
    """The compiled inspection paths (red's noisy heading included) against the numpy loop above
    with another random stream, from a start near red, across its heading (P about 0.2): P and
    mean T within 4.5 combined standard errors."""
    from dubins_nav import closed_loop as cl
    from dubins_nav import table_check

    table = small_inspection_table
    loop = cl.load(table)
    start, runs, dt = (0.15, 0.5, -2.0), 300, 0.02
    _, (c,) = table_check.run_check(table, [start], 0, runs, seed=5, dt=dt, max_time=60.0)
    pen, t = _numpy_inspection_loop(loop, start, runs, dt, 60.0, np.random.default_rng(99))
    p_ref = pen.mean()
    assert 0.05 < p_ref < 0.6
    se = math.sqrt(max(p_ref * (1 - p_ref), 1e-2) / runs * 2)
    assert abs(c.p_sim - p_ref) < 4.5 * se, (c.p_sim, p_ref, se)
    se_t = math.sqrt(2 * max(t.var(ddof=1), 1e-4) / runs)
    assert abs(c.t_sim - t.mean()) < 4.5 * se_t, (c.t_sim, t.mean(), se_t)


def test_a_tailchase_table_is_still_refused(tiny_tables, cli_here, tmp_path):
    out = tmp_path / "tailchase"
    res = cli_here("tables", "check", str(tiny_tables["tailchase"]), "-o", str(out))
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:") and "tailchase" in lines[0]
    assert not out.exists()
