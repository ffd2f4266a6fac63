"""The controllers as a library (dubins_nav.control): each controller decides what the function it
wraps decides (the numpy references, the compiled loops, the plain-Python search), flies its own
loop to the goal, and rejects wrong tables and wrong state shapes with a message naming them."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from conftest import ROOT, run_cli

SMALL_NAVIGATION = ["grid.r_w.points=10", "grid.phi_w.step=30*deg", "grid.r_o.points=10", "grid.phi_o.step=30*deg"]
SMALL_INSPECTION = ["grid.r.points=24", "grid.r.hi=1.2", "grid.phi.step=15*deg", "grid.alpha.step=15*deg",
                    "model.tail.phi_max=15*deg", "model.tail.alpha_max=30*deg", "solver.tol=1e-6",
                    "solver.coarse_levels=0"]
SMALL_SAFE = ["model.model=safe", "grid.r.points=12", "grid.phi.step=30*deg", "solver.coarse_levels=0"]


def _solve(problem, config, out, sets):
    args = ["solve", problem, ROOT / config, "-o", out, "-q"]
    for s in sets:
        args += ["--set", s]
    assert run_cli(*args) == 0
    return out


@pytest.fixture(scope="module")
def more_tables(tmp_path_factory):
    """A small navigation table (10 x 12 x 10 x 12), a small inspection table (24^3), a tiny safe
    obstacle table (8.31)."""
    d = tmp_path_factory.mktemp("api_tables")
    return {"navigation": _solve("navigation", "configs/demo/navigation.yaml", d / "nav.h5", SMALL_NAVIGATION),
            "inspection": _solve("inspection", "configs/ch9_inspection.yaml", d / "insp.h5", SMALL_INSPECTION),
            "safe": _solve("obstacle", "configs/demo/obstacle.yaml", d / "safe.h5", SMALL_SAFE)}


def _euler(pose, v, u, dt, n=10):
    x, y, th = pose
    for _ in range(n):
        x, y, th = x + dt / n * v * math.cos(th), y + dt / n * v * math.sin(th), th + dt / n * u
    return (x, y, (th + math.pi) % (2 * math.pi) - math.pi)


# ---------------------------------------------------------------- intercept (7.48)

@pytest.mark.parametrize("lookup", ["nearest", "linear"])
def test_intercept_decision_is_the_numpy_lookahead_of_7_48(tiny_tables, lookup):
    from dubins_nav.control import InterceptController
    from dubins_nav.control.lookahead import lookahead_control, lookahead_terms
    from dubins_nav.kinematics import relative_state

    ctl = InterceptController.from_table(tiny_tables["tailchase"], lookup=lookup)
    rng = np.random.default_rng(7)
    for _ in range(40):
        own = np.array([*rng.uniform(-1, 1, 2), rng.uniform(-math.pi, math.pi)])
        reds = np.column_stack([rng.uniform(-1.5, 1.5, (4, 2)), rng.uniform(-math.pi, math.pi, 4)])
        d = ctl(own, reds)
        rel = relative_state(own[None], reds)
        ref = lookahead_control(ctl.table, rel, ctl.candidates, lookup)
        T, H = lookahead_terms(ctl.table, rel, ctl.candidates, lookup)
        assert (d.u, d.index) == (ref.u, ref.index)
        np.testing.assert_allclose(d.time, T[d.index], rtol=1e-9)
        np.testing.assert_allclose(d.hazard, H[d.index], rtol=1e-9, atol=1e-9)
        assert d.red == int(np.argmin(T[d.index]))
        assert d.cost == pytest.approx(ref.cost[d.index], rel=1e-9)


@pytest.mark.parametrize("policy", ["lookahead", "nearest"])
def test_intercept_controller_flies_what_the_compiled_intercept_loop_flew(tiny_tables, policy):
    """On every state of a run of the simulator's loop (sim/kernels.py), the library decides the
    turn rate the loop applied."""
    from dubins_nav.control import InterceptController
    from dubins_nav.control import compiled
    from dubins_nav.sim import kernels

    ctl = InterceptController.from_table(tiny_tables["tailchase"], policy=policy)
    rng = np.random.default_rng(3)
    B = np.zeros(3)
    R = np.array([[0.8, 0.4, 0.5], [-0.5, 0.9, -1.0], [0.2, -1.0, 2.5], [1.2, -0.3, 3.0]])
    noise = 0.05 * rng.standard_normal((400, 4))
    k, _, _, _, trajB, trajR, u = kernels.intercept_loop(B, R, 0.05, 0.0, noise, 0.05, compiled.pack(ctl.table),
                                                          ctl.candidates, 0 if policy == "lookahead" else 1,
                                                          False, True)
    assert k > 20
    got = np.array([ctl(trajB[s], trajR[s]).u for s in range(k)])
    np.testing.assert_array_equal(got, u[:k])


def test_intercept_loop_of_the_users_own_kinematics_intercepts(tiny_tables):
    from dubins_nav.control import InterceptController

    ctl = InterceptController.from_table(tiny_tables["tailchase"])
    v_red = ctl.table.role.model.v_other
    blue, reds = (0.0, 0.0, 0.0), [(0.8, 0.4, 0.5), (-0.5, 0.9, -1.0), (0.2, -1.0, 2.5)]
    for k in range(1200):
        event, which = ctl.event(blue, reds)
        if event:
            break
        blue = _euler(blue, ctl.speed, ctl(blue, reds).u, 0.05)
        reds = [_euler(r, v_red, 0.0, 0.05) for r in reds]
    assert event == "intercept" and k * 0.05 < 30.0


# ---------------------------------------------------------------- obstacle navigation (5.38), (8.38)

@pytest.mark.parametrize("kind", ["hazard", "safe"])
def test_obstacle_decision_is_the_composition_over_every_obstacle(tiny_tables, more_tables, kind):
    """Culling to the table's range changes nothing: the composition over all 400 obstacles (the
    far ones at their far-field value 0) picks the same turn rate at the same cost."""
    from dubins_nav.control import ObstacleNavigator
    from dubins_nav.control.composition import composed_control
    from dubins_nav.control.tracking import relative

    obs_table = tiny_tables["obstacle"] if kind == "hazard" else more_tables["safe"]
    buffer = None if kind == "hazard" else 1000.0
    nav = ObstacleNavigator.from_tables(tiny_tables["waypoint"], obs_table, buffer=buffer)
    rng = np.random.default_rng(5)
    used = 0
    for _ in range(30):
        X = np.array([0.0, 0.0, rng.uniform(-math.pi, math.pi)])
        W = rng.uniform(-3, 3, 2)
        O = rng.uniform(-10, 10, (400, 2))
        d = nav(X, W, O)
        r_o, p_o = relative(X, O)
        r_w, p_w = relative(X, W)
        ref, _, _ = composed_control(nav.candidates, nav.waypoint, nav.obstacle, (r_w, p_w),
                                     np.column_stack([r_o, p_o]), nav.form, buffer)
        assert d.u == ref.u and d.fallback == ref.fallback
        np.testing.assert_allclose(d.cost, ref.cost, rtol=1e-12, atol=1e-9)
        np.testing.assert_array_equal(d.obstacles, np.flatnonzero(r_o <= nav.reach_radius))
        used += len(d.obstacles)
    assert used > 0


def test_obstacle_navigator_reaches_the_waypoint_in_a_plain_loop(tiny_tables):
    from dubins_nav.control import ObstacleNavigator

    nav = ObstacleNavigator.from_tables(tiny_tables["waypoint"])  # the waypoint table alone
    pose, W = (0.0, 0.0, 2.0), np.array([1.0, 0.8])
    for k in range(600):
        if nav.event(pose, W):
            break
        pose = _euler(pose, nav.speed, nav(pose, W).u, 0.1)
    direct = math.hypot(*W) / nav.speed
    assert nav.event(pose, W) == "reached" and k * 0.1 < 3 * direct


# ---------------------------------------------------------------- team assignment (9.20)-(9.27)

def test_team_start_assignment_is_the_brute_force_min_max(more_tables):
    from dubins_nav.control import TeamController
    from dubins_nav.control.lookahead import table_control

    tm = TeamController.from_table(more_tables["inspection"])
    rng = np.random.default_rng(11)
    for _ in range(10):
        B = np.column_stack([rng.uniform(-1, 1, (2, 2)), rng.uniform(-math.pi, math.pi, 2)])
        R = np.column_stack([rng.uniform(-1, 1, (3, 2)), rng.uniform(-math.pi, math.pi, 3)])
        d = tm(B, R)
        best = min(max(d.T[j, i] for j, i in enumerate(p)) for p in itertools.permutations(range(3), 2))
        assert d.assignment.cost == best and not d.switched
        rel = tm.relative(B, R)
        np.testing.assert_array_equal(d.u, table_control(tm.table, rel[[0, 1], d.targets], "nearest"))


def test_team_sequential_keeps_its_assignment_until_told_of_an_inspection(more_tables):
    from dubins_nav.control import TeamController

    tm = TeamController.from_table(more_tables["inspection"], mode="sequential")
    B = [(0.0, 0.0, 0.0), (0.5, -0.5, 1.0)]
    R = [(0.6, 0.5, 0.3), (-0.6, 0.4, 2.0), (0.1, -1.0, -1.0)]
    first = tm(B, R)
    swapped = [R[first.targets[1]], R[first.targets[0]], R[3 - sum(first.targets)]]  # blues' reds renumbered
    kept = tm(B, swapped, first.assignment)
    assert kept.assignment is first.assignment and not kept.switched
    assert tm(B, swapped, first.assignment, inspected=True).assignment.pairs == ((0, 1), (1, 0))
    with pytest.raises(ValueError, match="^current: .*pass inspected=True"):
        tm(B, R[:1], first.assignment)


def test_team_inspects_every_red_in_a_plain_loop(more_tables):
    from dubins_nav.control import TeamController

    for mode in ("sequential", "dynamic"):
        tm = TeamController.from_table(more_tables["inspection"], mode=mode)
        v_red = tm.table.role.model.v_other
        B = [(0.0, 0.0, 0.0), (0.5, -0.5, 1.0)]
        R = [(0.6, 0.5, 0.3), (-0.6, 0.4, 2.0), (0.1, -1.0, -1.0)]
        current, inspected, done = None, False, []
        for k in range(3000):
            hit = tm.inspections(B, R).any(axis=0)
            if hit.any():
                done.append(k)
                R = [r for i, r in enumerate(R) if not hit[i]]
                inspected = True
                if not R:
                    break
            d = tm(B, R, current, inspected)
            current, inspected = d.assignment, False
            B = [_euler(b, tm.speed, u, 0.1) for b, u in zip(B, d.u)]
            R = [_euler(r, v_red, 0.0, 0.1) for r in R]
        assert not R and len(done) == 3, mode


# ---------------------------------------------------------------- chapter 11 search

@pytest.mark.parametrize("controller", ["bfs", "dfs", "bfsc", "lookahead"])
def test_search_decision_is_the_plain_python_search(more_tables, controller):
    from dubins_nav.control import SearchNavigator
    from dubins_nav.control.navigation import reference_decide
    from dubins_nav.control.tracking import relative

    nav = SearchNavigator.from_table(more_tables["navigation"], controller=controller, n_max=3)
    rng = np.random.default_rng(2)
    failed = 0
    for _ in range(15):
        X = np.array([-1.5, 0.0, rng.uniform(-1, 1)])
        W = np.array([0.0, 0.0])
        O = np.column_stack([rng.uniform(-2.5, 1, 6), rng.uniform(-1, 1, 6)])
        d = nav(X, W, O)
        r_w, p_w = relative(X, W)
        r_o, p_o = relative(X, O)
        ref = reference_decide(nav.table, controller, r_w, p_w, r_o, p_o, nav.actions, nav.step, nav.n_max)
        assert (d.u_search, d.depth, d.failed, d.nodes) == (ref.u_search, ref.depth, ref.failed, ref.nodes)
        assert d.v_upper == pytest.approx(ref.v_upper, rel=1e-12)
        if d.failed:  # "ask for help": the max-hazard control (11.56) meanwhile
            failed += 1
            assert d.u == SearchNavigator.from_table(more_tables["navigation"], "max_hazard")(X, W, O).u
    assert failed < 15


def test_search_navigator_with_the_planners_help_flies_round_the_wall(more_tables):
    """Fig. 11.4's wall of 12 round the start: the navigator alone flies into it; with
    ``on_failure="planner"``, the previous decision's ``help`` passed back each step, it reaches the
    waypoint, never within 0.15 m of an obstacle; a wrong on_failure, or a clearance within the
    collision distance, is refused by name."""
    import yaml

    from dubins_nav.control import SearchNavigator
    from dubins_nav.kinematics import arc_step

    wall = yaml.safe_load(open(ROOT / "configs/ch11_fig11.4.yaml"))["obstacles"]
    O = np.array([[o["x"], o["y"]] for o in wall])
    W = np.array([1.0, 0.0])
    outcomes = {}
    for how in ("max_hazard", "planner"):
        nav = SearchNavigator.from_table(more_tables["navigation"], "bfsc", 3, [-1, 0, 1], on_failure=how)
        X, d, dmin, helped = np.array([-0.75, 0.0, 0.0]), None, np.inf, 0
        for k in range(600):
            if nav.event(X, W, O):
                break
            d = nav(X, W, O, help=d.help if d is not None else None)
            helped += d.help is not None
            px, py, th = arc_step(X[0], X[1], X[2], nav.speed, d.u, np.array([nav.step]))
            X = np.array([px[-1], py[-1], th[-1]])
            dmin = min(dmin, np.hypot(*(O - X[:2]).T).min())
        outcomes[how] = (nav.event(X, W, O), k, dmin, helped)
    assert outcomes["max_hazard"][0] == "collided" and outcomes["max_hazard"][1] < 40
    assert outcomes["planner"][0] == "reached" and outcomes["planner"][2] > 0.15 and outcomes["planner"][3] > 50
    with pytest.raises(ValueError, match="on_failure"):
        SearchNavigator.from_table(more_tables["navigation"], on_failure="pray")
    with pytest.raises(ValueError, match="clearance: expected metres above the collision distance d = 0.1"):
        SearchNavigator.from_table(more_tables["navigation"], on_failure="planner", clearance=0.05)


# ---------------------------------------------------------------- chapter 10 tracking

def test_tracker_orbits_far_from_buildings_and_escapes_a_shadow(tracking_tables):
    from dubins_nav.control import ShadowTracker
    from dubins_nav.control.tracking import orbit_control

    shadow, orbit = tracking_tables
    tr = ShadowTracker.from_tables(shadow, orbit, [(30.0, 0.0, 20.0, 20.0, 60.0)])
    T = np.array([0.0, 0.0])
    far = np.array([-50.0, 5.0, 1.0])  # the shadow lies behind the building, on +x
    d = tr(far, T)
    ref = orbit_control(tr.orbit, far, T)
    assert not d.in_shadow and (d.u, d.mode) == (ref.u, ref.mode) == (d.u, "orbit")
    inside = np.array([60.0, 0.0, math.pi / 2])  # behind the building: the target to its left
    d = tr(inside, T)
    assert d.in_shadow and d.mode == "escape" and d.u == tr.avoid.u_max
    assert len(d.obstacles) > 0


@pytest.mark.parametrize("policy", ["avoid", "orbit"])
def test_tracker_flies_what_the_urban_scenario_flew(tracking_tables, policy):
    """On every recorded state of a Fig. 10.5 run (sim/urban.py, 20 s), the tracker decides the
    turn rate the scenario applied."""
    from dubins_nav import config, sim
    from dubins_nav.control import ShadowTracker

    shadow, orbit = tracking_tables
    cfg, _ = config.load_as(ROOT / "configs/ch10_fig10.5.yaml",
                            [f"avoid_table={shadow}", f"orbit_table={orbit}", f"controllers=[{policy}]",
                             "timing.max_time=20"], "scenario", sim.registry(), "urban")
    rows = sim.get("urban").run(cfg, np.random.SeedSequence(4), record=True).series.rows
    target = {r["time"]: (r["x"], r["y"]) for r in rows if r["agent"] == "T"}
    flown = [r for r in rows if r["agent"] == policy]
    b = cfg.buildings[0]
    tr = ShadowTracker.from_tables(shadow, orbit, [(b.x, b.y, b.width, b.length, b.height, b.yaw)],
                                   cfg.altitude, cfg.h_min, reach=cfg.reach, policy=policy)
    modes = set()
    for r in flown:
        d = tr((r["x"], r["y"], r["heading"]), target[r["time"]])
        assert d.u == r["control"] and d.in_shadow == bool(r["in_shadow"]), r["time"]
        modes.add(d.mode)
    assert len(flown) == 200 and (modes >= {"avoid"} if policy == "avoid" else modes == {"orbit"})


# ---------------------------------------------------------------- bad input

def test_wrong_tables_name_the_file_and_what_was_expected(tiny_tables, tracking_tables, more_tables):
    from dubins_nav.control import (InterceptController, ObstacleNavigator, SearchNavigator, ShadowTracker,
                                    TableError, TeamController)

    t, (shadow, orbit) = tiny_tables, tracking_tables
    cases = [
        (lambda: InterceptController.from_table(t["inspection"]), t["inspection"], "needs a 'tailchase' table"),
        (lambda: TeamController.from_table(t["tailchase"]), t["tailchase"], "needs a 'inspection' table"),
        (lambda: ObstacleNavigator.from_tables(t["obstacle"]), t["obstacle"], "needs a 'waypoint' table"),
        (lambda: ObstacleNavigator.from_tables(t["waypoint"], t["waypoint"]), t["waypoint"],
         "needs a 'obstacle' table"),
        (lambda: SearchNavigator.from_table(t["waypoint"]), t["waypoint"], "needs a 'navigation' table"),
        (lambda: ShadowTracker.from_tables(orbit, orbit, [(30, 0, 20, 20, 60)]), orbit, "needs kind 'shadow'"),
        (lambda: ShadowTracker.from_tables(shadow, shadow, [(30, 0, 20, 20, 60)]), shadow, "needs kind 'orbit'"),
        (lambda: InterceptController.from_table(t["tailchase"], group="green"), t["tailchase"], "no group 'green'"),
        (lambda: TeamController.from_table(more_tables["safe"]), more_tables["safe"], "needs a 'inspection' table"),
    ]
    for make, path, expected in cases:
        with pytest.raises(TableError) as exc:
            make()
        msg = str(exc.value)
        assert msg.startswith(f"{path}: ") and expected in msg, msg


def test_wrong_state_shapes_name_the_argument(tiny_tables):
    from dubins_nav.control import InterceptController, ObstacleNavigator

    ctl = InterceptController.from_table(tiny_tables["tailchase"])
    nav = ObstacleNavigator.from_tables(tiny_tables["waypoint"], tiny_tables["obstacle"])
    for call, name in [(lambda: ctl((0, 0), [(1, 1, 0)]), "own_pose"), (lambda: ctl((0, 0, 0), [(1, 1)]), "red_poses"),
                       (lambda: ctl((0, 0, 0), np.zeros((0, 3))), "red_poses"),
                       (lambda: ctl((0, 0, math.nan), [(1, 1, 0)]), "own_pose"),
                       (lambda: nav((0, 0, 0), (1, 1, 0)), "waypoint"),
                       (lambda: nav((0, 0, 0), (1, 1), np.zeros((3, 3))), "obstacles"),
                       (lambda: InterceptController.from_table(tiny_tables["tailchase"], candidates=[0.9]),
                        "candidates"),
                       (lambda: InterceptController.from_table(tiny_tables["tailchase"], lookup="cubic"), "lookup")]:
        with pytest.raises(ValueError, match=f"^{name}: expected"):
            call()


# ---------------------------------------------------------------- the example

def test_example_own_loop_runs_and_reaches_its_goals(tiny_tables, tmp_path, capsys):
    """examples/own_loop.py: solves the demo planar tables itself (the tail chase is reused). Its
    ``main`` in this process (the script is ``raise SystemExit(main())``): a process of its own
    compiled or loaded every kernel again (88 s of a cold run on a loaded 2-core machine)."""
    import importlib.util
    import shutil

    shutil.copy(tiny_tables["tailchase"], tmp_path / "tailchase.h5")
    spec = importlib.util.spec_from_file_location("own_loop_example", ROOT / "examples/own_loop.py")
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    assert "raise SystemExit(main())" in (ROOT / "examples/own_loop.py").read_text()
    capsys.readouterr()
    assert example.main(["--tables", str(tmp_path), "--seed", "1"]) == 0
    lines = dict(line.split(": ", 1) for line in capsys.readouterr().out.strip().splitlines())
    assert lines["obstacles"].startswith("outcome reached") and lines["intercept"].startswith("outcome intercept")
    assert (tmp_path / "waypoint.h5").exists() and (tmp_path / "obstacle.h5").exists()
