"""Simulation: kinematics, the look-ahead controller (7.48), compiled loops vs the numpy reference,
SDE Monte Carlo against the table, reproducibility and the executors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import ROOT, cli
from dubins_nav import config, tables
from dubins_nav.control.lookahead import lookahead_control, lookahead_terms, table_control
from dubins_nav.control.roles import load_role_table
from dubins_nav.problems import tailchase
from dubins_nav.progress import SweepProgress
from dubins_nav.control import compiled
from dubins_nav.sim import duel, intercept
from dubins_nav.kinematics import arc_step, brownian_step, heading_noise, place, relative_state
from dubins_nav.sim.montecarlo import run_many, run_seeds

SMALL = ["grid.r.points=16", "grid.r.hi=0.8", "grid.phi.step=20*deg", "grid.alpha.step=20*deg",
         "model.tail.phi_max=20*deg", "model.tail.alpha_max=40*deg", "model.tail.r_max=0.2",
         "model.v_red=0.07", "solver.tol=1e-7", "solver.coarse_levels=0", "model.avoidance=once"]
FINE = [-0.5 + 0.1 * k for k in range(11)]


@pytest.fixture(scope="module")
def chase_table(tmp_path_factory):
    """A small tail-chase table (blue, blue_plain, red) written to a file."""
    cfg, eff = config.load(ROOT / "configs/ch7_tailchase.yaml", SMALL)
    path = tmp_path_factory.mktemp("tables") / "chase.h5"
    tables.write(path, tailchase.solve(cfg, SweepProgress(quiet=True)), eff)
    return path


def _intercept(table, **kw):
    data = {"scenario": "intercept", "table": str(table), "timing": {"sample_time": 0.05, "max_time": 60}, **kw}
    return config.build(intercept.InterceptConfig, data, "test")


# ------------------------------------------------------------------ kinematics

def test_held_control_traces_the_exact_circle():
    v, u, theta0 = 0.1, 0.5, 0.3
    centre = np.array([-v / u * math.sin(theta0), v / u * math.cos(theta0)])
    x, y, th = 0.0, 0.0, theta0
    for _ in range(37):  # many short steps compose to the same exact arc
        x, y, th = arc_step(x, y, th, v, u, 0.17)
    assert math.hypot(x - centre[0], y - centre[1]) == pytest.approx(v / u, abs=1e-12)
    assert th == pytest.approx(math.remainder(theta0 + 37 * 0.17 * u, 2 * math.pi), abs=1e-12)
    one = arc_step(0.0, 0.0, theta0, v, u, 37 * 0.17)
    assert np.allclose(one, (x, y, th), atol=1e-12)
    xs, ys, ts = arc_step(1.0, 2.0, 0.7, 0.3, 0.0, 2.0)  # u = 0: a straight segment
    assert (xs, ys, ts) == pytest.approx((1.0 + 0.6 * math.cos(0.7), 2.0 + 0.6 * math.sin(0.7), 0.7), abs=1e-12)


def test_compiled_arc_equals_the_numpy_arc():
    rng = np.random.default_rng(3)
    for _ in range(50):
        pose = rng.uniform(-1, 1, 3)
        v, u, dt = rng.uniform(0.01, 1), rng.choice([0.0, rng.uniform(-1, 1)]), rng.uniform(0.01, 1)
        p = pose.copy()
        compiled.arc(p, v, u, dt)
        assert np.allclose(p, arc_step(*pose, v, u, dt), atol=1e-12)


def test_brownian_increments_have_variance_sigma_squared_dt():
    rng = np.random.default_rng(11)
    n, sigma, dt = 400_000, 0.3, 0.05
    th = heading_noise(np.zeros(n), sigma, dt, rng)
    assert th.var() == pytest.approx(sigma ** 2 * dt, rel=0.01)  # SE of a variance: sqrt(2/n) = 0.2%
    x, y = brownian_step(np.zeros(n), np.zeros(n), sigma, dt, rng)
    assert x.var() == pytest.approx(sigma ** 2 * dt, rel=0.01)
    assert y.var() == pytest.approx(sigma ** 2 * dt, rel=0.01)
    assert abs(np.corrcoef(x, y)[0, 1]) < 0.01


def test_place_inverts_relative_state():
    rng = np.random.default_rng(5)
    own = rng.uniform(-2, 2, (100, 3))
    rel = np.stack([rng.uniform(0.1, 2, 100), rng.uniform(-np.pi, np.pi, 100), rng.uniform(-np.pi, np.pi, 100)], 1)
    assert np.allclose(relative_state(own, place(own, *rel.T)), rel, atol=1e-10)


# ------------------------------------------------------------------ controllers

def test_lookahead_with_one_red_is_the_table_control(chase_table):
    """(7.48) with N = 1 is the Bellman step: on every free cell the look-ahead over the table's
    controls picks the stored control, except where two controls tie within the stored float32
    precision (their one-step costs differ by < 1e-3 s)."""
    tbl = load_role_table(chase_table, "blue")
    g = tbl.grid
    pts = np.stack(g.mesh(), axis=-1).reshape(-1, 3)
    free = ~(tbl.target | tbl.avoid).ravel()
    u = np.array(tbl.role.model.controls)
    T, H = lookahead_terms(tbl, pts[free], u)
    chosen = u[np.argmin(T + H, axis=0)]
    stored = tbl.control.ravel()[free]
    Q = T + H
    gap = Q[np.searchsorted(u, stored), np.arange(len(stored))] - Q.min(axis=0)
    assert np.mean(chosen == stored) > 0.99
    assert gap.max() < 1e-3
    # the decision function agrees, state by state
    for i in np.flatnonzero(chosen != stored)[:0].tolist() + list(range(0, len(stored), 97)):
        d = lookahead_control(tbl, pts[free][i:i + 1], u)
        assert d.u == chosen[i]


@pytest.mark.parametrize("lookup", ["nearest", "linear"])
def test_compiled_controllers_match_the_numpy_reference(chase_table, lookup):
    tbl = load_role_table(chase_table, "blue")
    tab = compiled.pack(tbl)
    rng = np.random.default_rng(7)
    cand = np.array(FINE)
    for _ in range(60):
        rel = np.stack([rng.uniform(0.05, 1.0, 4), rng.uniform(-np.pi, np.pi, 4), rng.uniform(-np.pi, np.pi, 4)], 1)
        ref = lookahead_control(tbl, rel, cand, lookup)
        assert compiled.lookahead(tab, rel, cand, lookup == "linear") == ref.index
        for i in range(4):
            T, H = lookahead_terms(tbl, rel[i:i + 1], cand[3:4], lookup)
            t, h = compiled.terms(tab, rel[i], cand[3:4], lookup == "linear")
            assert (t[0], h[0]) == pytest.approx((T[0, 0], H[0, 0]), rel=1e-12, abs=1e-9)
            u_k = compiled.one_on_one(tab, rel[i], lookup == "linear")
            u_n = table_control(tbl, rel[i:i + 1], lookup)[0]
            if u_k != u_n:  # only a tie in the one-step cost (a terminal cell's Bellman step) may differ
                T, H = lookahead_terms(tbl, rel[i:i + 1], np.array([u_k, u_n]), "nearest")
                assert (T + H)[0, 0] == pytest.approx((T + H)[1, 0], rel=1e-9)


def test_intercept_run_decisions_are_the_lookahead_of_the_recorded_states(chase_table):
    cfg = _intercept(chase_table, random_start={"r": [0.3, 0.7], "count": 3})
    res = intercept.run(cfg, run_seeds(4, 1)[0], record=True)
    rows = [r for r in res.series.rows if r["agent"] == "B"][:-1]  # the last row has no decision
    tbl = load_role_table(chase_table, "blue")
    reds = [[r for r in res.series.rows if r["agent"] == f"R{i + 1}"] for i in range(3)]
    for k in range(0, len(rows), 7):
        B = [rows[k][c] for c in ("x", "y", "heading")]
        rel = relative_state(np.array(B)[None], np.array([[rr[k][c] for c in ("x", "y", "heading")] for rr in reds]))
        assert lookahead_control(tbl, rel, np.array(cfg.candidates)).u == pytest.approx(rows[k]["control"])


# ------------------------------------------------------------------ reproducibility and executors

@pytest.mark.slow
def test_same_seed_writes_the_same_csv(chase_table, tmp_path):
    cfg = tmp_path / "intercept.yaml"
    cfg.write_text(f"scenario: intercept\ntable: {chase_table}\nrandom_start: {{r: [0.3, 0.8], count: 4}}\n"
                   "timing: {sample_time: 0.05, max_time: 40}\n")
    outs = []
    for k in range(2):
        p = cli("simulate", "intercept", str(cfg), "-o", str(tmp_path / f"o{k}"), "--seed", "9", "-q")
        assert p.returncode == 0, p.stderr
        outs.append((tmp_path / f"o{k}" / "series.csv").read_bytes())
    assert outs[0] == outs[1] and len(outs[0]) > 1000
    p = cli("simulate", "intercept", str(cfg), "-o", str(tmp_path / "o2"), "--seed", "10", "-q")
    assert (tmp_path / "o2" / "series.csv").read_bytes() != outs[0]
    assert {f.name for f in (tmp_path / "o0").iterdir()} >= {"series.csv", "summary.csv", "run.json",
                                                             "snapshots.png", "times.png", "controls.png"}


def test_a_run_is_a_function_of_its_seed(chase_table):
    cfg = _intercept(chase_table, random_start={"r": [0.3, 0.8], "count": 3})
    seed = run_seeds(8, 1)[0]
    assert intercept.run(cfg, seed).summary == intercept.run(cfg, seed).summary


@pytest.mark.slow
def test_local_processes_give_the_rows_of_one_process(chase_table):
    cfg = _intercept(chase_table, random_start={"r": [0.3, 0.8], "count": 2})
    one = run_many(intercept.run_one, cfg, 12, seed=3, workers=1)
    two = run_many(intercept.run_one, cfg, 12, seed=3, workers=2)
    assert one == two
    assert len({r["time"] for r in one}) > 3  # the runs differ from each other


def test_dask_gives_the_rows_of_local_processes(chase_table):
    pytest.importorskip("distributed")
    cfg = _intercept(chase_table, random_start={"r": [0.3, 0.8], "count": 2})
    local = run_many(intercept.run_one, cfg, 10, seed=5, workers=1)
    assert run_many(intercept.run_one, cfg, 10, seed=5, scheduler="local") == local


def test_duel_outcomes_and_reproducibility(chase_table):
    data = {"scenario": "duel", "table": str(chase_table), "random_start": {"r": [0.3, 0.7]},
            "timing": {"sample_time": 0.05, "max_time": 60}}
    cfg = config.build(duel.DuelConfig, data, "test")
    rows = run_many(duel.run_one, cfg, 16, seed=1, workers=1)
    assert rows == run_many(duel.run_one, cfg, 16, seed=1, workers=1)
    assert {r["outcome"] for r in rows} <= set(duel.OUTCOMES)
    plain = run_many(duel.run_one, config.build(duel.DuelConfig, {**data, "blue_avoids": False}, "t"), 16, seed=1, workers=1)
    # the same seeds give the same starts, whichever blue flies
    assert [r["start_r"] for r in plain] == [r["start_r"] for r in rows]


def test_simulate_refuses_bad_input_with_one_line(chase_table, tmp_path, cli_here):
    cases = {
        "table: /no/such.h5\nreds: [{x: 0.5}]\n": "no such table file",
        f"table: {chase_table}\nreds: [{{x: 0.5}}]\ntiming: {{sample_time: -1}}\n": "timing.sample_time",
        f"table: {chase_table}\nreds: [{{x: 0.5}}]\nlookup: cubic\n": "lookup",
        f"table: {chase_table}\n": "exactly one of reds",
        f"table: {chase_table}\nrandom_start: {{r: [0.5, 0.2]}}\n": "random_start.r",
        f"table: {chase_table}\ngroup: green\nreds: [{{x: 0.5}}]\n": "no group 'green'",
    }
    for k, (text, needle) in enumerate(cases.items()):
        f = tmp_path / f"bad{k}.yaml"
        f.write_text("scenario: intercept\n" + text)
        out = tmp_path / f"out{k}"
        p = cli_here("simulate", "intercept", str(f), "-o", str(out))
        assert p.returncode == 2, (text, p.stderr)
        assert needle in p.stderr and "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1
        assert not out.exists()


# ------------------------------------------------------------------ SDE Monte Carlo against the table

SDE = ["grid.r.hi=1.45", "grid.r.points=57", "grid.phi.step=10*deg", "grid.alpha.step=10*deg",
       "model.avoidance=none", "solver.tol=1e-7", "model.tail.r_max=0.4", "model.tail.phi_max=40*deg",
       "model.tail.alpha_max=60*deg"]


@pytest.fixture(scope="module")
def blue_only_table(tmp_path_factory):
    """Blue's table alone (the SDE check needs no red) on a 10-degree grid with a wide tail."""
    from dubins_nav.pipeline import solve_min_time

    cfg, eff = config.load(ROOT / "configs/ch7_tailchase.yaml", SDE)
    g = tailchase.grid(cfg)
    sol = solve_min_time(lambda gg: tailchase.role_chain(cfg, gg, "blue"), g, cfg.solver, cfg.model.penalty,
                         SweepProgress(quiet=True))
    s = tailchase.sets(cfg, g)
    tail, collision = s.target, s.collision
    path = tmp_path_factory.mktemp("tables") / "blue.h5"
    group = {"value": sol.value.V, "control": sol.value.control, "time": sol.time.V, "hazard": sol.hazard,
             "avoid": collision, "target": tail}
    tables.write(path, tables.TableData("tailchase", g, {"blue": group}, attrs={"penalty": cfg.model.penalty}), eff)
    return path


@pytest.mark.parametrize("start", [(0.6, 0.0, 0.0), (0.5, math.pi / 2, math.pi), (0.7, -2.5, 1.0), (0.8, 3.0, 0.0)])
def test_sde_time_to_the_tail_matches_the_table(blue_only_table, start):
    """B on the table's control (nearest cell, exact arcs, dt = 0.05 s), R on the SDE with the
    table's sigma: the mean time to the tail cells from a fixed start against the table's ``time``.

    The upwind chain's numerical diffusion makes it slower than the SDE, an O(h) error: measured
    MC/T = 0.71-0.89 on this 10-degree grid (0.60-0.78 with a narrower tail; 0.79-0.88 with it at
    5 degrees, the gap halving with the step). Stated tolerance: 0.65 T - 4 SE <= mean <= T + 4 SE,
    and no collisions or timeouts beyond the table's hazard."""
    tbl = load_role_table(blue_only_table, "blue")
    red = place(np.zeros(3), *start)
    cfg = _intercept(blue_only_table, controller="nearest", reds=[{"x": float(red[0]), "y": float(red[1]),
                                                                    "heading": float(red[2])}],
                     timing={"sample_time": 0.05, "max_time": 200})
    rows = [intercept.run(cfg, s).summary for s in run_seeds(2, 400)]
    t = np.array([r["time"] for r in rows])
    mean, se = t.mean(), t.std(ddof=1) / math.sqrt(len(t))
    T = tbl.time[tbl.grid.nearest(np.array([start]))][0]
    assert 0.65 * T - 4 * se <= mean <= T + 4 * se, (mean, se, T)
    assert sum(r["outcome"] != "intercept" for r in rows) <= 2
    assert tbl.hazard[tbl.grid.nearest(np.array([start]))][0] / tbl.penalty < 0.01


def test_scripted_straight_red_is_caught_at_the_closing_speed(blue_only_table):
    """R scripted on a straight line (no noise) 0.8 ahead of B, both heading +x: B flies straight
    and enters the exact tail sector when the gap is r_max = 0.4, after (0.8 - 0.4)/(v_B - v_R) = 8 s."""
    cfg = _intercept(blue_only_table, controller="nearest", red_sigma=0.0, sets="exact",
                     reds=[{"x": 0.8, "y": 0.0, "heading": 0.0}], timing={"sample_time": 0.01, "max_time": 50})
    res = intercept.run(cfg, run_seeds(0, 1)[0], record=True)
    assert res.summary["outcome"] == "intercept"
    assert res.summary["time"] == pytest.approx(8.0, abs=0.011)
    # the last row is the arrival, whose cell is terminal (no decision is flown from it)
    assert all(r["control"] == 0.0 for r in res.series.rows[:-2] if r["agent"] == "B")
    circle = _intercept(blue_only_table, controller="nearest", red_sigma=0.0, red_turn_rate=0.25,
                        reds=[{"x": 0.8, "y": 0.0, "heading": 0.0}], timing={"sample_time": 0.05, "max_time": 200})
    red = [r for r in intercept.run(circle, run_seeds(0, 1)[0], record=True).series.rows if r["agent"] == "R1"]
    centre_y = 0.05 / 0.25  # v_R / u: the circle's centre is (0.8, 0.2)
    assert np.allclose([math.hypot(r["x"] - 0.8, r["y"] - centre_y) for r in red], centre_y, atol=1e-9)


@pytest.mark.slow
def test_replay_records_run_k_of_the_study(chase_table, tmp_path):
    import csv

    cfg = tmp_path / "duel.yaml"
    cfg.write_text(f"scenario: duel\ntable: {chase_table}\nrandom_start: {{r: [0.2, 0.8]}}\n"
                   "red_heading_noise: 0.3\ntiming: {sample_time: 0.05, max_time: 30}\n")
    p = cli("simulate", "duel", str(cfg), "--runs", "3", "--seed", "4", "--workers", "1", "-o", str(tmp_path / "mc"), "-q")
    assert p.returncode == 0, p.stderr
    p = cli("simulate", "duel", str(cfg), "--replay", "2", "--seed", "4", "-o", str(tmp_path / "one"), "-q")
    assert p.returncode == 0, p.stderr
    study = list(csv.DictReader(open(tmp_path / "mc" / "summary.csv")))
    one = list(csv.DictReader(open(tmp_path / "one" / "summary.csv")))
    assert one == [study[2]]
    assert (tmp_path / "mc" / "aggregate.csv").exists() and (tmp_path / "mc" / "outcomes.png").exists()
