"""The compiled step loops against the Python loops kept as their references: same seed, same
outcome, series equal to float tolerance, on the tiny tables of conftest.py (seconds).

- inspection: ``inspection.loop.simulate_mode`` (the compiled ``advance`` between the steps where
  the assignment may change) against ``inspection.reference.simulate_mode`` (the Python loop), and
  its pieces: the reds' tracks, the bottleneck cost (9.20) and the lower bound;
- duel, intercept: ``kernels.duel_loop`` / ``kernels.intercept_loop`` against a numpy step loop of
  the controllers of ``control.lookahead`` (written here);
- navigation: the compiled flight against the Python flight (``navigation.loop.fly``);
- obstacles, urban: their compiled flights against ``obstacles.reference`` and
  ``urban.reference`` in tests/test_obstacles_loop.py and tests/test_urban_loop.py.
"""

from __future__ import annotations

import math

import numpy as np
import pytest


@pytest.fixture(scope="module")
def team_table(tmp_path_factory, small_inspection):
    """The small inspection table of conftest.py (24 x 24 x 24 cells), written as a file."""
    from dubins_nav import tables
    from dubins_nav.problems import inspection
    from dubins_nav.progress import SweepProgress

    cfg, effective = small_inspection
    path = tmp_path_factory.mktemp("loops") / "small_inspection.h5"
    tables.write(path, inspection.solve(cfg, SweepProgress(quiet=True)), effective)
    return path


def _team(table, **over):
    from dubins_nav import config
    from dubins_nav.sim.inspection.schema import TeamInspectionConfig

    data = {"scenario": "inspection", "table": str(table),
            "blues": [{"x": 0.0, "y": 0.2, "heading": 0.0}, {"x": 0.0, "y": -0.2, "heading": 0.0}],
            "reds": [{"x": 0.7, "y": 0.35, "heading": 0.3}, {"x": 0.8, "y": -0.3, "heading": -0.4},
                     {"x": 0.5, "y": 0.0, "heading": 0.7}],
            "timing": {"sample_time": 0.1, "max_time": 300.0}, **over}
    return config.build(TeamInspectionConfig, data, "test")


def _same_mode_run(a, b):
    """Two ``ModeRun`` alike: summary (NaN equal to NaN), inspections and switches (floats to 1e-12)."""
    assert a.summary.keys() == b.summary.keys()
    for k in a.summary:
        x, y = a.summary[k], b.summary[k]
        if isinstance(x, float) and math.isnan(x):
            assert isinstance(y, float) and math.isnan(y), k
        else:
            assert x == y, (k, x, y)
    assert a.inspections == b.inspections
    assert len(a.switches) == len(b.switches)
    for s, t in zip(a.switches, b.switches):
        assert s.keys() == t.keys()
        for k in s:
            assert s[k] == pytest.approx(t[k], rel=1e-12) if isinstance(s[k], float) else s[k] == t[k]


@pytest.mark.parametrize("over", [{}, {"p": 0.01, "red_sigma": 0.4}, {"inspect_by": "assigned"},
                                  {"threshold_on": "reference", "p": 0.02}],
                         ids=["default", "many-switches", "inspect-by-assigned", "threshold-on-reference"])
def test_inspection_compiled_loop_is_the_python_loop(team_table, over):
    from dubins_nav.control.roles import load_role_table
    from dubins_nav.sim.engine import streams
    from dubins_nav.sim.inspection import loop, reference, world
    from dubins_nav.sim.montecarlo import run_seeds

    cfg = _team(team_table, **over)
    tbl = load_role_table(cfg.table, "/")
    m = tbl.role.model
    sigma = cfg.red_sigma if cfg.red_sigma is not None else m.sigma_other
    thr = world.threshold_of(cfg, tbl)
    inspected = switches = 0
    for seed in run_seeds(4, 6):
        (rng_a,) = streams(seed, 1)
        (rng_b,) = streams(seed, 1)
        ref_tracks = world.RedTracks(world.pose_array(cfg.reds), m.v_other, sigma, cfg.timing.sample_time, rng_a)
        tracks = world.TrackArray(world.pose_array(cfg.reds), m.v_other, sigma, cfg.timing.sample_time, rng_b, chunk=64)
        for mode in cfg.modes:
            a = reference.simulate_mode(cfg, tbl, ref_tracks, mode, thr)
            b = loop.simulate_mode(cfg, tbl, tracks, mode, thr)
            _same_mode_run(a, b)
            inspected += len(b.inspections)
            switches += len(b.switches)
        k = min(len(ref_tracks._poses), tracks.poses.shape[0])
        assert k > 64 and np.array_equal(np.array(ref_tracks._poses[:k]), tracks.poses[:k])  # to the bits
    assert inspected > 0
    if over.get("p") == 0.01:
        assert switches > 0  # the switching path was exercised


def test_inspection_recorded_run_is_the_study_run(team_table):
    """A recorded run (the step body at every step) ends as the study's row (compiled between events)."""
    from dubins_nav.sim import inspection
    from dubins_nav.sim.montecarlo import run_one, run_seeds

    cfg = _team(team_table, p=0.01, red_sigma=0.4)
    for k, seed in enumerate(run_seeds(9, 3)):
        row = run_one(cfg, k, seed)
        rec = inspection.run(cfg, seed, record=True).summary
        assert {key: str(v) for key, v in row.items() if key != "run"} == {key: str(v) for key, v in rec.items()}


def test_bottleneck_is_the_min_max_assignment_cost():
    """The compiled C^o (binary search + matching) is minmax_assignment's cost, bit for bit, and the
    lower bound is cost_lower_bound, on random tables with ties and impossible pairs, N < M and N >= M."""
    from dubins_nav.control.assignment import cost_lower_bound, minmax_assignment
    from dubins_nav.sim.inspection import compiled

    rng = np.random.default_rng(1)
    for _ in range(300):
        n, m = int(rng.integers(1, 6)), int(rng.integers(1, 7))
        T = rng.choice([0.5, 1.0, 2.0, 3.5, 7.0], size=(n, m)) if rng.random() < 0.5 else rng.uniform(0, 10, (n, m))
        T[rng.random((n, m)) < 0.2] = np.inf
        assert compiled._bottleneck(T) == minmax_assignment(T).cost
        assert compiled._lower_bound(T) == cost_lower_bound(T)


def test_compiled_arcs_are_the_numpy_arcs_to_the_bits():
    from dubins_nav.sim.inspection import compiled
    from dubins_nav.kinematics import arc_step

    rng = np.random.default_rng(2)
    for u in (-0.5, 0.0, 0.5, 1e-10, rng.uniform(-1, 1)):
        B = rng.uniform(-3, 3, (20, 3))
        x, y, th = arc_step(B[:, 0], B[:, 1], B[:, 2], 0.1, np.full(20, u), 0.1)
        for j in range(20):
            p = B[j].copy()
            compiled.blue_arc(p, 0.1, u, 0.1)
            assert (p[0], p[1], p[2]) == (x[j], y[j], th[j])


# ---------------------------------------------------------------- duel and intercept

def _python_duel(cfg, blue, red, B, R, noiseB, noiseR, dt):
    """The duel as a numpy step loop (control.lookahead's table control; events by the tables' cells)."""
    from dubins_nav.control.lookahead import table_control
    from dubins_nav.kinematics import arc_step, relative_state, wrap

    traj = []
    for k in range(noiseB.shape[0] + 1):
        traj.append((B.copy(), R.copy()))
        relB, relR = relative_state(B, R), relative_state(R, B)
        eB, eR = _cell_event(blue, relB), _cell_event(red, relR)
        if "collision" in (eB, eR):
            return "collision", k, traj
        if eB == "tail":
            return "blue_tail", k, traj
        if eR == "tail":
            return "red_tail", k, traj
        if k == noiseB.shape[0]:
            return "timeout", k, traj
        uB, uR = table_control(blue, relB[None], cfg.lookup)[0], table_control(red, relR[None], cfg.lookup)[0]
        B = np.array(arc_step(*B, blue.role.model.v_self, uB, dt))
        R = np.array(arc_step(*R, red.role.model.v_self, uR, dt))
        B[2], R[2] = wrap(B[2] + noiseB[k]), wrap(R[2] + noiseR[k])


def _cell_event(tbl, rel):
    from dubins_nav.grid import EDGE_EPS

    cell = tbl.grid.nearest(rel[None])
    if tbl.grid.axes[0].coords()[cell[0][0]] <= tbl.role.sector.collision + EDGE_EPS:
        return "collision"
    return "tail" if tbl.target[cell][0] else ""


def test_duel_compiled_loop_is_the_python_loop(tiny_tables):
    from dubins_nav import config
    from dubins_nav.control.roles import load_role_table
    from dubins_nav.control import compiled
    from dubins_nav.sim import duel, kernels
    from dubins_nav.sim.montecarlo import run_seeds
    from dubins_nav.sim.outcomes import DUEL_NAMES

    path = tiny_tables["tailchase"]
    cfg = config.build(duel.DuelConfig, {"scenario": "duel", "table": str(path),
                                         "timing": {"sample_time": 0.05, "max_time": 40},
                                         "blue_heading_noise": 0.3, "red_heading_noise": 0.3}, "t")
    blue, red = load_role_table(path, "blue"), load_role_table(path, "red")
    rng = np.random.default_rng(3)
    ends = set()
    for _ in range(8):
        B = np.array([0.0, 0.0, rng.uniform(-np.pi, np.pi)])
        R = np.array([rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-np.pi, np.pi)])
        nB, nR = 0.3 * np.sqrt(0.05) * rng.standard_normal((2, 800))
        k, code, _, trajB, trajR, _, _ = kernels.duel_loop(B, R, nB, nR, 0.05, compiled.pack(blue), compiled.pack(red),
                                                           False, True)
        outcome, k_ref, traj = _python_duel(cfg, blue, red, B, R, nB, nR, 0.05)
        assert (DUEL_NAMES[code], k) == (outcome, k_ref)
        np.testing.assert_allclose(trajB, np.array([b for b, _ in traj]), atol=1e-12)
        np.testing.assert_allclose(trajR, np.array([r for _, r in traj]), atol=1e-12)
        ends.add(outcome)
    assert run_seeds(0, 1)  # the module's seeds import
    assert len(ends) >= 2, ends


def test_intercept_compiled_loop_is_the_python_loop(tiny_tables):
    from dubins_nav.control.lookahead import lookahead_control
    from dubins_nav.control.roles import load_role_table
    from dubins_nav.control import compiled
    from dubins_nav.sim import kernels
    from dubins_nav.kinematics import arc_step, relative_state, wrap

    tbl = load_role_table(tiny_tables["tailchase"], "blue")
    m = tbl.role.model
    cand = np.round(np.arange(-0.5, 0.51, 0.1), 10)
    rng = np.random.default_rng(4)
    for _ in range(6):
        B = np.array([0.0, 0.0, 0.0])
        R = np.stack([rng.uniform(-1.5, 1.5, 3), rng.uniform(-1.5, 1.5, 3), rng.uniform(-np.pi, np.pi, 3)], 1)
        noise = m.sigma_other * np.sqrt(0.05) * rng.standard_normal((600, 3))
        k, code, which, _, trajB, trajR, ctl = kernels.intercept_loop(B, R, m.v_other, 0.0, noise, 0.05,
                                                                      compiled.pack(tbl), cand, 0, False, True)
        b, r = B.copy(), R.copy()
        for j in range(k + 1):
            np.testing.assert_allclose(trajB[j], b, atol=1e-12)
            np.testing.assert_allclose(trajR[j], r, atol=1e-12)
            if j == k:
                break
            dec = lookahead_control(tbl, relative_state(b[None], r), cand)
            # the kernel's pick is the numpy pick, or one tied with it to rounding (the sums' order)
            pick = int(np.flatnonzero(cand == ctl[j])[0])
            assert dec.u == ctl[j] or dec.cost[pick] <= dec.cost.min() + 1e-12 * abs(dec.cost.min()), (j, dec)
            u = ctl[j]
            b = np.array(arc_step(*b, m.v_self, u, 0.05))
            x, y, th = arc_step(r[:, 0], r[:, 1], r[:, 2], m.v_other, 0.0, 0.05)
            r = np.stack([x, y, wrap(th + noise[j])], axis=1)
        events = [_cell_event(tbl, relative_state(b, r[i])) for i in range(3)]
        assert (code != 0) == any(events)


# ---------------------------------------------------------------- navigation

def test_navigation_compiled_flight_is_the_python_flight(nav_table):
    from dubins_nav import config
    from dubins_nav.sim.engine import child_seeds
    from dubins_nav.sim.montecarlo import run_seeds
    from dubins_nav.sim.navigation import loop, world as nav_world
    from dubins_nav.sim.navigation.schema import NavigationScenarioConfig

    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    _, _, path = nav_table
    cfg, _ = config.load_as(root / "configs/ch11_study.yaml", [f"table={path}", "random.counts=[4]",
                                                               "timing.max_time=6"],
                            "scenario", {"navigation": NavigationScenarioConfig}, "navigation")
    s = nav_world.setup(cfg)
    for k, seed in enumerate(run_seeds(5, 3)):
        n = nav_world.obstacle_count(cfg, k)
        w, noise_seed = child_seeds(seed, 2)
        X, W, O = nav_world.initial_world(cfg, n, np.random.default_rng(w))
        noise = np.random.default_rng(noise_seed).standard_normal((60, n, 2))
        for c in ("bfs", "lookahead"):
            a = loop.fly(cfg, s, c, X, W, O, noise, record=True)
            b = loop.fly(cfg, s, c, X, W, O, noise, record=False)
            assert (a.outcome, a.steps, a.failures) == (b.outcome, b.steps, b.failures)
            assert abs(a.time - b.time) < 1e-9
