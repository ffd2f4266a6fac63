"""Chapter 11: the 4-D waypoint-and-obstacle table and its controllers, against known answers.

All on the demo grid (16 x 18 x 16 x 18) or smaller: the obstacle-free table equals the 2-D
waypoint table, H / M equals the chain's hit probability, Monte Carlo of the chain matches P and T
(Theorem 2), the compiled searches equal the plain-Python reference, (.7) counts the full tree.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from conftest import ROOT, cli

DEMO = ROOT / "configs/demo/navigation.yaml"


def test_obstacle_free_table_is_the_planar_waypoint_table():
    """With no collision cells the obstacle block only adds self-consistent moves: the 4-D value
    equals the 2-D waypoint problem's (8.18) with sigma_w = 0 in every obstacle cell (to the solver
    tolerance; times are ~20 s)."""
    from dubins_nav import config
    from dubins_nav.mca import optimal_value
    from dubins_nav.problems import navigation, waypoint

    cfg, _ = config.load(DEMO, ["grid.r_w.points=10", "grid.r_o.points=8", "grid.phi_w.step=30*deg",
                                "grid.phi_o.step=45*deg"])
    free = dataclasses.replace(cfg, model=dataclasses.replace(cfg.model, d=0.0))  # no r_o <= d cell
    g4 = navigation.grid(free)
    res4 = optimal_value(navigation.chain(free, g4), 1e-10, 100_000)
    wcfg, _ = config.load(ROOT / "configs/demo/waypoint.yaml", [
        "model.model=wind", "model.sigma_w=0", "model.u_max=1", "model.controls=[-1, 0, 1]",
        "grid.r.points=10", "grid.phi.step=30*deg"])
    g2 = waypoint.grid(wcfg)
    res2 = optimal_value(waypoint.chain(wcfg, g2), 1e-10, 100_000)
    assert res4.stats.converged and res2.stats.converged
    assert float(res2.V.max()) > 15.0
    err = np.abs(res4.V - res2.V[:, :, None, None]).max()
    assert err < 1e-6, err


@pytest.mark.slow
def test_coarse_to_fine_start_gives_the_same_4d_tables_in_fewer_sweeps():
    """Started from the 8 x 9 x 8 x 9 solution (resampled axis by axis, no 4-D mesh), the demo
    grid's value and time solves stop at the tables of a start from M and 0 (within 1e-5 s at
    tol 1e-7), with fewer value sweeps on the fine grid."""
    from dubins_nav import config
    from dubins_nav.pipeline import solve_min_time
    from dubins_nav.problems import navigation
    from dubins_nav.progress import SweepProgress

    sols = []
    for levels in (0, 1):
        cfg, _ = config.load(DEMO, ["solver.tol=1e-7", f"solver.coarse_levels={levels}"])
        g = navigation.grid(cfg)
        sols.append(solve_min_time(lambda gg: navigation.chain(cfg, gg), g, cfg.solver, cfg.model.penalty,
                                   SweepProgress(quiet=True)))
    plain, started = sols
    assert all(s.value.stats.converged and s.time.stats.converged for s in sols)
    assert np.abs(started.value.V - plain.value.V).max() < 1e-5
    assert np.abs(started.time.V - plain.time.V).max() < 1e-5
    assert started.value.stats.sweeps < plain.value.stats.sweeps


def test_hazard_over_M_is_the_chains_hit_probability(nav_cfg, nav_table):
    """(11.40) on the chain: H / M = V/M - T/M equals the policy evaluation of the probability of
    ending in r_o <= d (cost 0, 1 on collision, 0 on the target) to 1e-5."""
    from dubins_nav.mca import policy_evaluation
    from dubins_nav.problems import navigation

    cfg, data, _ = nav_table
    g = navigation.grid(cfg)
    ch = navigation.chain(cfg, g)
    collision = navigation.sets(cfg, g).collision
    pchain = dataclasses.replace(ch, cost=np.zeros_like(ch.cost),
                                 terminal_value=np.ascontiguousarray(np.broadcast_to(collision, g.shape), dtype=float))
    controls = np.array(cfg.model.turn_rates)
    policy = np.abs(data.whole()["control"][..., None] - controls).argmin(axis=-1).astype(np.int8)
    P = policy_evaluation(pchain, policy, 1e-10, 200_000, V0=0.0)
    assert P.stats.converged
    prob = data.whole()["probability"]
    assert 0.2 < float(prob[~(ch.terminal)].max()) <= 1.0
    assert np.abs(prob - P.V).max() < 1e-5


def test_theorem2_monte_carlo_of_the_chain_matches_P_and_T(nav_cfg, nav_table):
    """Theorem 2 on the chain: from cells whose P = H/M lies in (0.1, 0.9), 3000 runs of the chain
    under the table's policy end in the collision set with frequency P (within 4.5 binomial standard
    errors: all five cells pass with probability > 0.9999 if P is right) and every run ends in one of
    the two sets (the probabilities sum to one); the mean time matches T within 4.5 standard errors."""
    from dubins_nav.mca.montecarlo import simulate_chain
    from dubins_nav.problems import navigation

    cfg, data, _ = nav_table
    g = navigation.grid(cfg)
    ch = navigation.chain(cfg, g)
    collision = navigation.sets(cfg, g).collision
    coll = np.broadcast_to(collision, g.shape).ravel()
    controls = np.array(cfg.model.turn_rates)
    policy = np.abs(data.whole()["control"][..., None] - controls).argmin(axis=-1).astype(np.int8)
    P, T = data.whole()["probability"], data.whole()["time"]
    cells = np.argwhere((P > 0.1) & (P < 0.9) & ~ch.terminal)
    rng = np.random.default_rng(3)
    picks = cells[rng.choice(len(cells), 5, replace=False)]
    n = 3000
    for k, cell in enumerate(picks):
        times, ends = simulate_chain(ch, policy, tuple(cell), n, seed=11 + k)
        assert np.all(ends >= 0) and np.all(ch.terminal.ravel()[ends])  # absorbed, never cut
        hit = coll[ends].mean()
        p = float(P[tuple(cell)])
        assert abs(hit - p) < 4.5 * np.sqrt(p * (1 - p) / n), (cell, hit, p)
        t = float(T[tuple(cell)])
        assert abs(times.mean() - t) < 4.5 * times.std() / np.sqrt(n), (cell, times.mean(), t)


def test_compiled_searches_equal_the_reference(nav_table):
    """BFS, DFS, BFSC and the one-step look-ahead: the numba kernels and the plain-Python reference
    give the same decision (action, depth, failure, node count; values to 1e-9) on 150 random
    scenes of 0-7 obstacles, nearest and linear lookups."""
    from dubins_nav.control import navigation as nav

    _, _, path = nav_table
    t = nav.load_navigation_table(path)
    rng = np.random.default_rng(5)
    acts = np.array([-1.0, 0.0, 1.0])
    failures = 0
    for _ in range(150):
        N = int(rng.integers(0, 8))
        rw, pw = rng.uniform(0.1, 2.0), rng.uniform(-np.pi, np.pi)
        ro, po = rng.uniform(0.12, 2.2, N), rng.uniform(-np.pi, np.pi, N)
        for c in ("lookahead",) + nav.SEARCHES:
            for linear in (True, False):
                a = nav.decide(t, c, rw, pw, ro, po, acts, 0.1, 3, linear)
                b = nav.reference_decide(t, c, rw, pw, ro, po, acts, 0.1, 3, linear)
                assert (a.u_search, a.depth, a.failed, a.nodes) == (b.u_search, b.depth, b.failed, b.nodes), (c, a, b)
                assert abs(a.v_best - b.v_best) <= 1e-9 * max(1.0, abs(b.v_best))
                failures += a.failed
    assert failures > 0  # the failure path was exercised too


def test_failed_search_visits_the_whole_tree(nav_table):
    """(.7): a search that fails evaluates p + ... + p^n_max nodes (39 for 3 actions and
    n_max = 3; BFSC only the p n_max constant sequences), and reports failure."""
    from dubins_nav.control import navigation as nav

    assert nav.tree_nodes(3, 3) == 39 and nav.tree_nodes(5, 5) == 3905
    _, _, path = nav_table
    t = nav.load_navigation_table(path)
    acts = np.array([-1.0, 0.0, 1.0])
    # boxed in: obstacles all around at the collision radius' edge, none of the sequences helps
    po = np.linspace(-np.pi, np.pi, 12, endpoint=False)
    ro = np.full(12, 0.12)
    for c, want in (("bfs", 39), ("dfs", 39), ("bfsc", 9)):
        d = nav.decide(t, c, 1.0, 0.0, ro, po, acts, 0.1, 3)
        assert d.failed and d.nodes == want and d.depth == 3, (c, d)


def test_max_hazard_takes_the_tables_control_at_the_worst_obstacle(nav_table):
    """(11.56): the decision is the control table at the nearest cell of the obstacle of the largest H."""
    from dubins_nav.control import navigation as nav

    _, data, path = nav_table
    t = nav.load_navigation_table(path, hazard=True)
    ro, po = np.array([1.5, 0.4, 0.9]), np.array([0.3, 0.2, -2.0])
    d = nav.decide(t, "max_hazard", 1.2, 0.5, ro, po, np.array([-1.0, 0.0, 1.0]), 0.1, 3, linear=False)
    H = [t.hazard[t.grid.nearest(np.array([1.2, 0.5, r, p]))] for r, p in zip(ro, po)]
    i = int(np.argmax(H))
    assert d.obstacle == i
    assert d.u == float(data.whole()["control"][t.grid.nearest(np.array([1.2, 0.5, ro[i], po[i]]))])


def test_cli_solve_refuses_a_grid_too_large_and_bad_config(tmp_path, cli_here):
    """Memory is estimated before allocation: a too-small allowance refuses with one line, exit 2,
    no table; a collision radius inside the first r_o row is a config error naming the key."""
    out = tmp_path / "nav.h5"
    p = cli_here("solve", "navigation", str(DEMO), "-o", str(out), "--set", "memory_fraction=1e-9")
    assert p.returncode == 2 and "grid 16x18x16x18" in p.stderr and "GiB" in p.stderr
    assert p.stderr.count("error:") == 1
    assert "Traceback" not in p.stderr and not out.exists()
    p = cli_here("solve", "navigation", str(DEMO), "-o", str(out), "--set", "model.d=0.01")
    assert p.returncode == 2 and "model.d" in p.stderr and not out.exists()


def test_memory_estimate_of_the_paper_grid():
    """The paper grid's 52.9 M cells, solved on its mirror half (27.2 M) by the config's lean
    settings: the estimate (``mca.workspace.product_solve_bytes`` and the rounding to float32 of
    the halves, the larger) is 0.81 GiB; the solve peaked at 0.78 GiB RSS (813,968 kB), under the
    1 GiB the chapter 11 table may take. On the whole grid (solver.mirror: false) the per-cell part
    doubles."""
    import dataclasses

    from dubins_nav import config
    from dubins_nav.problems import navigation

    cfg, _ = config.load(ROOT / "configs/ch11_navigation.yaml")
    g = navigation.grid(cfg)
    assert g.shape == (101, 72, 101, 72) and g.size == 52_881_984
    assert navigation.solved_grid(cfg, g).shape == (101, 37, 101, 72)
    need = navigation.memory_bytes(cfg, g)
    assert 813_968 * 1024 < need < 1.0 * 2**30   # not below the measured peak, within the target
    whole = dataclasses.replace(cfg, solver=dataclasses.replace(cfg.solver, mirror=False))
    per_cell = need - navigation.BASE_BYTES
    assert 1.9 * per_cell < navigation.memory_bytes(whole, g) - navigation.BASE_BYTES < 2.0 * per_cell


# ---------------------------------------------------------------- the scenario (section 11.5)

def _study_cfg(path, *sets):
    from dubins_nav import config, sim

    cfg, _ = config.load_as(ROOT / "configs/ch11_study.yaml", [f"table={path}", "timing.max_time=6",
                            "random.counts=[2, 5]", *sets], "scenario", sim.registry(), "navigation")
    return cfg


def test_study_runs_are_reproducible_with_common_random_numbers(nav_table):
    """The same seed gives the same row; the compared searches see the same world and the same
    obstacle motion (their recorded obstacle positions agree while both fly); run k places
    counts[k % 2] obstacles."""
    from dubins_nav.sim import navigation as scen
    from dubins_nav.sim.engine import child_seeds
    from dubins_nav.sim.navigation import loop, world as nav_world
    from dubins_nav.sim.montecarlo import run_seeds

    _, _, path = nav_table
    cfg = _study_cfg(path)
    seeds = run_seeds(7, 2)
    a, b = scen.run(cfg, seeds[1]).summary, scen.run(cfg, seeds[1]).summary
    assert a == b and a["obstacles"] == 5 and scen.run(cfg, seeds[0]).summary["obstacles"] == 2
    assert {"outcome_bfs", "outcome_dfs", "outcome_bfsc"} <= set(a)
    s = nav_world.setup(cfg)
    world, noise_seed = child_seeds(seeds[1], 2)
    X, W, O = nav_world.initial_world(cfg, 5, np.random.default_rng(world))
    noise = np.random.default_rng(noise_seed).standard_normal((60, 5, 2))
    f1 = loop.fly(cfg, s, "bfs", X, W, O, noise, record=True)
    f2 = loop.fly(cfg, s, "dfs", X, W, O, noise, record=True)
    o1 = [(r["time"], r["x"], r["y"]) for r in f1.series.rows if r["agent"] == "O3"]
    o2 = [(r["time"], r["x"], r["y"]) for r in f2.series.rows if r["agent"] == "O3"]
    k = min(len(o1), len(o2)) - 1  # the last row is each flight's own end time
    assert k >= 10 and o1[:k] == o2[:k]


@pytest.mark.slow
def test_single_run_series_and_plots_then_cli_study(nav_table, tmp_path, cli_here):
    """A single run records per step V_upper, the depth used and failures, the obstacles stay put
    when stationary, and plot_run writes the two PNGs; a 4-run CLI study writes study.csv with one
    row per (controller, N) and the collision rates' Wilson intervals; a missing table, or a planner
    clearance within the collision distance, is one line and no output."""
    import csv

    from dubins_nav import config, sim
    from dubins_nav.sim import navigation as scen
    from dubins_nav.sim.montecarlo import run_seeds
    from dubins_nav.sim.run_folder import write_rows

    _, _, path = nav_table
    cfg, _ = config.load_as(ROOT / "configs/ch11_fig11.4.yaml", [f"table={path}", "search.actions=[-1, 0, 1]",
                            "timing.max_time=3"], "scenario", sim.registry(), "navigation")
    res = scen.run(cfg, run_seeds(0, 1)[0], record=True)
    out = tmp_path / "one"
    out.mkdir()
    write_rows(out / "series.csv", res.series.rows)
    assert {p.name for p in scen.plot_run(res, out)} == {"snapshots.png", "search.png"}
    rows = res.series.rows
    b = [r for r in rows if r["agent"] == "B" and "V_upper" in r]
    assert len(b) >= 25 and {"depth", "failed", "nodes"} <= set(b[0])
    assert res.summary["failures"] == sum(r["failed"] for r in b)
    assert len({(r["x"], r["y"]) for r in rows if r["agent"] == "O1"}) == 1  # stationary
    out = tmp_path / "study"
    p = cli("simulate", "navigation", str(ROOT / "configs/ch11_study.yaml"), "--set", f"table={path}",
            "--set", "timing.max_time=4", "--set", "random.counts=[2, 6]", "--runs", "4", "--workers", "1",
            "-o", str(out), "-q")
    assert p.returncode == 0, p.stderr
    study = list(csv.DictReader(open(out / "study.csv")))
    assert [(r["controller"], r["N"], r["runs"]) for r in study] == [
        (c, n, "2") for c in ("bfs", "dfs", "bfsc") for n in ("2", "6")]
    for r in study:
        assert 0.0 <= float(r["lo"]) <= float(r["p_collided"]) <= float(r["hi"]) <= 1.0
    assert (out / "study.png").exists()
    p = cli_here("simulate", "navigation", str(ROOT / "configs/ch11_study.yaml"), "--set", "table=nowhere.h5", "-o",
            str(tmp_path / "x"), "-q")
    assert p.returncode == 2 and "nowhere.h5" in p.stderr and "Traceback" not in p.stderr
    p = cli_here("simulate", "navigation", str(ROOT / "configs/ch11_fig11.4.yaml"), "--set", f"table={path}", "--set",
            "search.clearance=0.1", "-o", str(tmp_path / "y"), "-q")
    assert p.returncode == 2 and "search.clearance: expected more than the collision distance d = 0.1" in p.stderr
    assert "Traceback" not in p.stderr and not (tmp_path / "y").exists()


@pytest.mark.parametrize("on_failure", ["max_hazard", "planner"])
def test_compiled_flight_loop_equals_the_python_loop(nav_table, on_failure):
    """The compiled step loop (Monte Carlo) and the recorded Python loop fly the same flight: same
    outcome, steps, failures, depth and helped steps, times to 1e-9 s, on 6 study worlds for every
    controller, with either answer to a failed search."""
    from dubins_nav.sim.engine import child_seeds
    from dubins_nav.sim.navigation import loop, world as nav_world
    from dubins_nav.sim.montecarlo import run_seeds

    _, _, path = nav_table
    cfg = _study_cfg(path, "random.counts=[3, 12]", f"search.on_failure={on_failure}")
    s = nav_world.setup(cfg)
    for k, seed in enumerate(run_seeds(3, 6)):
        n = nav_world.obstacle_count(cfg, k)
        world, noise_seed = child_seeds(seed, 2)
        X, W, O = nav_world.initial_world(cfg, n, np.random.default_rng(world))
        noise = np.random.default_rng(noise_seed).standard_normal((60, n, 2))
        for c in ("bfs", "dfs", "bfsc", "lookahead", "max_hazard"):
            a = loop.fly(cfg, s, c, X, W, O, noise, record=True)
            b = loop.fly(cfg, s, c, X, W, O, noise, record=False)
            same = ((a.outcome, a.steps, a.failures, a.max_depth, a.help_steps)
                    == (b.outcome, b.steps, b.failures, b.max_depth, b.help_steps))
            assert same, (k, c, a, b)
            assert abs(a.time - b.time) < 1e-9 and abs(a.min_distance - b.min_distance) < 1e-12


def test_planner_path_is_the_known_detour_round_one_disc_and_matches_the_naive_graph():
    """The planner's shortest path round one disc of radius c from (-1, 0) to (1, 0): two tangents
    and the arc between, 2 sqrt(1 - c^2) + c (pi - 2 acos(c)); the 16-corner polygon keeps the
    clearance, so its path is longer, by at most 1 / cos(pi / 16) - 1 = 2 %. On random worlds the
    compiled A* gives the naive graph's (shapely and scipy's Dijkstra) length to 1e-12 and its
    first corner; a clear line ends at the goal itself."""
    import math

    from dubins_nav.control import planner

    c = 0.3
    x, y, L, ok = planner.shortest_path_corner(-1.0, 0.0, 1.0, 0.0, np.array([0.0]), np.array([0.0]), c)
    exact = 2 * math.sqrt(1 - c * c) + c * (math.pi - 2 * math.acos(c))
    assert ok and exact <= L <= exact * 1.0197 and math.hypot(x, y) >= c
    assert planner.shortest_path_corner(-1.0, 0.5, 1.0, 0.5, np.array([0.0]), np.array([0.0]), c)[:3] == (
        1.0, 0.5, 2.0)
    rng = np.random.default_rng(5)
    for N in (6, 15, 30):
        O = rng.uniform(-1.5, 1.5, (N, 2))
        fast = planner.shortest_path_corner(-1.5, 0.1, 1.4, -0.2, O[:, 0].copy(), O[:, 1].copy(), 0.2)
        slow = planner.naive_corner(-1.5, 0.1, 1.4, -0.2, O[:, 0], O[:, 1], 0.2)
        assert fast[3] == slow[3]
        if fast[3]:
            assert abs(fast[2] - slow[2]) <= 1e-12 * slow[2] and fast[:2] == slow[:2]


def test_planner_help_takes_the_uav_round_the_semicircular_wall(nav_table):
    """Fig. 11.4's wall (12 obstacles on a half circle round the start, the UAV facing it): every
    0.3 s sequence raises V_upper and the max-hazard fallback flies into the wall (collided within
    4 s); asking the planner for help (search.on_failure: planner) reaches the waypoint, never
    nearer an obstacle than 0.2 m, after a detour round the wall's end (more than the 17.5 s of the
    straight line, less than 60 s). The compiled loop flies the helped flight the Python loop does."""
    from dubins_nav import config, sim
    from dubins_nav.sim.navigation import loop, world as nav_world

    _, _, path = nav_table
    base = [f"table={path}", "search.actions=[-1, 0, 1]", "search.n_max=3", "timing.max_time=60"]
    flights = {}
    for how in ("max_hazard", "planner"):
        cfg, _ = config.load_as(ROOT / "configs/ch11_fig11.4.yaml", [*base, f"search.on_failure={how}"], "scenario",
                                sim.registry(), "navigation")
        s = nav_world.setup(cfg)
        X, W, O = nav_world.initial_world(cfg, 12, np.random.default_rng(0))
        noise = np.zeros((600, 12, 2))
        flights[how] = loop.fly(cfg, s, "bfsc", X, W, O, noise, record=False)
    alone, helped = flights["max_hazard"], flights["planner"]
    assert alone.outcome == "collided" and alone.time < 4.0 and alone.help_steps == 0
    assert helped.outcome == "reached" and 17.5 < helped.time < 40.0
    assert helped.min_distance > 0.15 and helped.failures >= 1 and helped.help_steps > 50
    recorded = loop.fly(cfg, s, "bfsc", X, W, O, noise, record=True)
    assert (recorded.outcome, recorded.steps, recorded.failures, recorded.help_steps) == (
        helped.outcome, helped.steps, helped.failures, helped.help_steps)
    assert abs(recorded.time - helped.time) < 1e-9
    rows = [r for r in recorded.series.rows if r["agent"] == "B" and "helped" in r]
    assert sum(r["helped"] for r in rows) == helped.help_steps


def _self_images(grid):
    """Cells that the reflection (phi_w, phi_o) -> (-phi_w, -phi_o) maps onto themselves: where
    u and -u tie exactly, so a solve may take either."""
    n1, n3 = grid.shape[1], grid.shape[3]
    own = np.zeros(grid.shape, dtype=bool)
    for j1 in (0, n1 // 2):
        for j3 in (0, n3 // 2):
            own[:, j1, :, j3] = True
    return own


def test_mirror_half_solve_gives_the_whole_grids_tables(nav_cfg, nav_table):
    """The demo table solved on its mirror half (16 x 10 x 16 x 18, the default) and unfolded
    equals the whole grid's solve (solver.mirror: false) to 1e-6 of the value (tol 1e-8; float32
    tables, H = V - T rounded at V's scale; measured 1.1e-7), the control wherever it is not an exact tie: only on cells that are their own image,
    where the two solves take u and -u."""
    from dubins_nav.problems import navigation
    from dubins_nav.progress import SweepProgress

    cfg, half, _ = nav_table
    whole = dataclasses.replace(cfg, solver=dataclasses.replace(cfg.solver, mirror=False))
    full = navigation.solve(whole, SweepProgress(quiet=True))
    a, b = half.whole(), full.whole()
    assert half.solver["/"]["value"]["method"].endswith("+mirror")
    assert not full.solver["/"]["value"]["method"].endswith("+mirror")
    scale = np.maximum(np.abs(b["value"]).astype(float), 1.0)  # H = V - T in float32: V's rounding
    for name in ("value", "time", "hazard"):
        assert np.max(np.abs(a[name].astype(float) - b[name]) / scale) < 1e-6, name
    g = navigation.grid(cfg)
    differ = a["control"] != b["control"]
    assert np.all(_self_images(g)[differ])
    assert np.all(a["control"][differ] == -b["control"][differ])
    # the unfolded tables are symmetric: V(phi_w, phi_o) = V(-phi_w, -phi_o)
    n1, n3 = g.shape[1], g.shape[3]
    image = a["value"][:, (n1 - np.arange(n1)) % n1][:, :, :, (n3 - np.arange(n3)) % n3]
    assert np.max(np.abs(image.astype(float) - a["value"]) / np.maximum(np.abs(a["value"]), 1.0)) < 1e-6


def test_mirror_chain_moves_across_its_ends_onto_the_image_and_solves_like_a_dense_system():
    """The half chain's law (chain_law, independent of the kernels) sends a move off phi_w = 0 to
    the image cell (index n/2 - 1, phi_o negated) and one off phi_w = -pi to index 1; the
    expected time of one symmetric policy from a dense solve of that law equals the line kernel's
    evaluation on the half (mirror ends read by the kernel) and the whole grid's, to 1e-8 s."""
    from conftest import dense_expected_time
    from dubins_nav import config
    from dubins_nav.mca import chain_law, policy_evaluation, optimal_value
    from dubins_nav.problems import navigation

    cfg, _ = config.load(DEMO, ["grid.r_w.points=8", "grid.r_o.points=6", "grid.phi_w.step=45*deg",
                                "grid.phi_o.step=45*deg"])
    g = navigation.grid(cfg)
    m = navigation.mirror(cfg, g)
    assert m is not None
    half = m.half(g)
    assert half.shape == (8, 5, 6, 8)
    ch_half = m.mark(navigation.chain(cfg, half))
    targets, probs, dt = chain_law(ch_half, np.zeros(half.size, dtype=np.int8))
    idx = np.arange(half.size).reshape(half.shape)
    c = (4, 4, 3, 3)                                   # phi_w = 0, phi_o = -45 deg
    assert targets[idx[c], 3] == idx[4, 3, 3, 5]       # up from phi_w = 0: the image of +45 deg
    c = (4, 0, 3, 2)                                   # phi_w = -pi, phi_o = -90 deg
    assert targets[idx[c], 2] == idx[4, 1, 3, 6]       # down from -pi: the image of -pi - 45 deg
    # a symmetric policy: the whole grid's value solve, its half's controls, unfolded
    res = optimal_value(navigation.chain(cfg, g), 1e-9, 100_000, V0=cfg.model.penalty, method="line")
    pol_half = np.ascontiguousarray(res.policy[:, :half.shape[1]])
    policy = m.unfold_policy(pol_half, g, len(cfg.model.turn_rates), ch_half.terminal)
    T_whole = policy_evaluation(navigation.chain(cfg, g).time_chain(), policy, 1e-11, 200_000,
                                method="line").V
    tchain = ch_half.time_chain()
    T_half = policy_evaluation(tchain, pol_half, 1e-11, 200_000, method="line").V
    T_dense = dense_expected_time(tchain, pol_half)
    free = ~tchain.terminal.ravel()
    finite = np.isfinite(T_whole[:, :half.shape[1]]).ravel() & free
    assert finite.sum() > 0.9 * free.sum()
    assert np.abs(T_dense[finite] - T_half.ravel()[finite]).max() < 1e-8
    assert np.abs(T_half.ravel()[finite] - T_whole[:, :half.shape[1]].ravel()[finite]).max() < 1e-8


def test_mirror_is_not_used_where_the_symmetry_or_the_kernel_is_missing():
    """Asymmetric controls or an odd number of bearings: the whole grid is solved; point
    Gauss-Seidel refuses a mirrored chain rather than sweep it wrongly."""
    from dubins_nav import config
    from dubins_nav.mca import optimal_value
    from dubins_nav.mca.operator import UnsupportedChain
    from dubins_nav.pipeline import uses_mirror
    from dubins_nav.problems import navigation

    cfg, _ = config.load(DEMO, ["model.controls=[-1, 0, 0.5]"])
    assert navigation.mirror(cfg, navigation.grid(cfg)) is None
    cfg, _ = config.load(DEMO, ["grid.phi_w.step=24*deg"])           # 15 bearings
    assert navigation.mirror(cfg, navigation.grid(cfg)) is None
    cfg, _ = config.load(DEMO, ["solver.method=gauss-seidel"])
    assert not uses_mirror(cfg.solver)
    assert navigation.solved_grid(cfg, navigation.grid(cfg)) == navigation.grid(cfg)
    g = navigation.grid(cfg)
    m = navigation.mirror(cfg, g)
    ch = m.mark(navigation.chain(cfg, m.half(g)))
    with pytest.raises(UnsupportedChain, match="mirror"):
        optimal_value(ch, 1e-6, 10, method="gauss-seidel")
