"""Chapters 5 and 8: the composed controllers (5.38), (8.38)-(8.41) and the obstacle scenario.

Tables are solved here at the paper's resolution (101 x 72, a few seconds in all), so behaviour
checks (Fig. 5.6: circle, do not crash) use the real tables.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from dubins_nav import config
from dubins_nav.control import composition as comp
from dubins_nav.control.planar import load_planar_table
from dubins_nav.grid import Axis, Grid
from dubins_nav.sim import montecarlo, obstacles as ob, theory
from dubins_nav.sim.culling import first_contact, swept_contact

ROOT = Path(__file__).resolve().parents[1]


def _solve(name: str, out: Path) -> Path:
    from dubins_nav import tables
    from dubins_nav.problems import get
    from dubins_nav.progress import SweepProgress

    cfg, effective = config.load(ROOT / f"configs/{name}.yaml")
    data = get(cfg.problem).solve(cfg, SweepProgress(quiet=True))
    tables.write(out, data, effective)
    return out


@pytest.fixture(scope="session")
def tabs(tmp_path_factory):
    d = tmp_path_factory.mktemp("planar")
    return {n: _solve(n, d / f"{n}.h5") for n in
            ("ch5_waypoint", "ch5_obstacle", "ch8_waypoint_wind", "ch8_obstacle_safe")}


def _scenario(tabs, chapter: int = 8, **over):
    data = {"scenario": "obstacles",
            "waypoint_table": str(tabs["ch8_waypoint_wind" if chapter == 8 else "ch5_waypoint"]),
            "obstacle_table": str(tabs["ch8_obstacle_safe" if chapter == 8 else "ch5_obstacle"])}
    data.update(over)
    return config.build(ob.CONFIG, data, "test")


# ------------------------------------------------------------------ the look-ahead and composition

def test_lookahead_is_the_table_chains_one_step_law(tabs):
    """Rates, dt and neighbour values of the look-ahead equal the table chain's own law
    (mca.chain.local_law with the chain's ends) at every cell, for the hazard (absorbing at
    R_max) and the safe table (reflecting)."""
    from dubins_nav.mca.chain import local_law
    from dubins_nav.problems import obstacle
    from dubins_nav.problems.planar import planar_drift_at

    for name in ("ch5_obstacle", "ch8_obstacle_safe"):
        tbl = load_planar_table(tabs[name])
        cfg, _ = config.load(ROOT / f"configs/{name}.yaml")
        ch = obstacle.chain(cfg, tbl.grid)
        r, phi = tbl.grid.mesh()
        idx = tuple(np.indices(tbl.grid.shape).reshape(2, -1))
        u = np.array([-0.5, -0.2, 0.0, 0.35, 0.5])
        (b_r, b_phi), (s_r, s_phi) = planar_drift_at(r.ravel()[None], phi.ravel()[None], u[:, None], tbl.v, tbl.sigma)
        targets, probs, dt = local_law(tbl.grid, idx, (b_r, b_phi), (s_r, s_phi), ch.lo_mode, ch.hi_mode)
        flat = np.concatenate([tbl.value.ravel(), [0.0] * 4])  # absorbing targets -1-k: H = 0 outside
        expect = tbl.cost * dt + np.einsum("unk,nk->un", probs, flat[targets])
        got = comp.composition_terms(tbl, r.ravel(), phi.ravel(), u)
        assert np.allclose(got.hat, expect, rtol=1e-12, atol=1e-9 * tbl.penalty)
        gen = (got.hat - tbl.cost * dt - got.value[None]) / dt  # hat = c dt + V + dt L V
        assert np.allclose(got.gen, gen, rtol=1e-9, atol=1e-6 * tbl.penalty)


@pytest.mark.parametrize("name", ["ch5_waypoint", "ch8_waypoint_wind", "ch8_obstacle_safe", "ch5_obstacle"])
def test_lookahead_off_the_grid_is_the_nearest_cells_law(tabs, name):
    """Anywhere (in range, below R_min, beyond R_max with and without the waypoint's extension,
    any bearing) the look-ahead is the chain's law (mca.chain.local_law) at the nearest cell; with
    the extension, rows beyond R_max are virtual, valued V(R_max, phi) + (extra rows) dr / v."""
    from dubins_nav.mca.chain import END_CODES, REFLECT, local_law
    from dubins_nav.problems.planar import planar_drift_at

    tbl = load_planar_table(tabs[name])
    ax_r, ax_p = tbl.grid.axes
    rng = np.random.default_rng(1)
    r = np.concatenate([rng.uniform(0.0, 2.2, 400), rng.uniform(2.0, 9.0, 100)])
    phi = rng.uniform(-4.0, 4.0, len(r))
    u = np.array([-0.5, -0.1, 0.0, 0.5])
    for extend in (False, True):
        i = np.maximum(np.rint((r - ax_r.lo) / ax_r.step).astype(np.int64), 0)
        if not extend:
            i = np.minimum(i, ax_r.n - 1)
        j = ax_p.nearest(phi)
        n_virtual = int(i.max()) + 2 if extend else ax_r.n
        big = Grid((Axis(ax_r.name, ax_r.lo, ax_r.step, n_virtual), ax_p))
        rows = np.arange(n_virtual)
        V = tbl.value[np.minimum(rows, ax_r.n - 1)] + (np.maximum(rows - (ax_r.n - 1), 0)[:, None] * (ax_r.step / tbl.v)
                                                       if extend else 0.0)
        hi = REFLECT if extend else END_CODES[tbl.hi_end.kind]
        (b_r, b_phi), (s_r, s_phi) = planar_drift_at(big.axes[0].coords()[i][None], ax_p.coords()[j][None],
                                                     u[:, None], tbl.v, tbl.sigma)
        targets, probs, dt = local_law(big, (i, j), (b_r, b_phi), (s_r, s_phi), np.array([REFLECT, 0]),
                                       np.array([hi, 0]))
        flat = np.concatenate([V.ravel(), [tbl.hi_end.value] * 4])  # absorbing targets -1-k
        got = comp.composition_terms(tbl, r, phi, u, extend)
        assert np.allclose(got.value, V[i, j], rtol=0, atol=0)
        expect = tbl.cost * dt + np.einsum("unk,nk->un", probs, flat[targets])
        assert np.allclose(got.hat, expect, rtol=1e-12, atol=1e-9 * max(tbl.penalty, 1.0))
        assert np.allclose(got.gen, (got.hat - tbl.cost * dt - got.value[None]) / dt, rtol=1e-9,
                           atol=1e-6 * max(tbl.penalty, 1.0))


@pytest.mark.parametrize("name", ["ch8_waypoint_wind", "ch8_obstacle_safe", "ch5_obstacle"])
@pytest.mark.parametrize("form", comp.FORMS)
def test_single_table_lookahead_returns_the_tables_own_control(tabs, name, form):
    """For one table the look-ahead over its controls is its Bellman step: the stored control
    wins wherever the minimum is not a tie (both forms), on >= 99% of the free cells."""
    tbl = load_planar_table(tabs[name])
    from dubins_nav.tables import Table

    t = Table(tabs[name])
    control = t.array("control", "/")
    free = np.ones(tbl.grid.shape, bool)
    for mask in ("target", "collision"):
        if mask in t.datasets["/"]:
            free &= ~t.array(mask, "/").astype(bool)
    r, phi = (m[free] for m in tbl.grid.mesh())
    u = np.asarray(tbl.controls)
    terms = comp.composition_terms(tbl, r, phi, u)
    cost = terms.gen if form == "consistent" else terms.hat
    best = u[np.argmin(cost, axis=0)]
    srt = np.sort(cost, axis=0)
    clear = (srt[1] - srt[0]) > 1e-6 * (1.0 + np.abs(srt[0]))
    agree = best == control[free]
    assert agree[clear].mean() >= 0.99, agree[clear].mean()


@pytest.mark.parametrize("chapter, obstacle_value", [(5, "value"), (8, "value"), (8, "hazard")])
@pytest.mark.parametrize("form", comp.FORMS)
def test_far_obstacle_leaves_the_waypoint_control(tabs, chapter, obstacle_value, form):
    """With one obstacle beyond the obstacle table's range the composed control (and its cost)
    equals the waypoint table's control, with or without culling, at 300 random states."""
    from dubins_nav.control.planar import cached_planar_table

    cfg = _scenario(tabs, chapter, obstacle_value=obstacle_value, form=form, buffer=1000.0,
                    obstacles=[{"x": 0.0, "y": 5.0}])
    wp = cached_planar_table(cfg.waypoint_table)
    obs = cached_planar_table(cfg.obstacle_table, obstacle_value)
    u = np.asarray(wp.controls)
    rng = np.random.default_rng(3)
    for _ in range(300):
        rel_w = (rng.uniform(0.06, 6.0), rng.uniform(-math.pi, math.pi))
        rel_o = [[rng.uniform(obs.r_max + 0.02, 12.0), rng.uniform(-math.pi, math.pi)]]
        alone, _, _ = comp.composed_control(u, wp, None, rel_w, np.zeros((0, 2)), form)
        with_far, _, _ = comp.composed_control(u, wp, obs, rel_w, rel_o, form, 1000.0)
        assert with_far.u == alone.u and not with_far.fallback
        assert np.allclose(with_far.cost, alone.cost)


def test_no_feasible_control_falls_back_to_the_most_cautious():
    """(8.39) infeasible for every candidate: the fallback minimises the largest obstacle
    look-ahead (ties by the composite cost); feasible candidates are otherwise preferred."""
    u = np.array([-0.5, 0.0, 0.5])
    w = comp.Terms(gen=np.array([[-1.0], [-0.5], [0.2]]), hat=np.array([[10.0], [10.5], [11.0]]),
                   value=np.array([10.0]))
    o = comp.Terms(gen=np.array([[5.0, 0.0], [1.0, 0.0], [0.0, 0.0]]),
                   hat=np.array([[3000.0, 2.0], [2500.0, 2.0], [2600.0, 2.0]]), value=np.array([2600.0, 2.0]))
    d = comp.compose(u, w, o, "consistent", buffer=1000.0)
    assert d.fallback and d.u == 0.0 and not d.feasible.any()
    d = comp.compose(u, w, o, "consistent", buffer=2550.0)
    assert not d.fallback and d.u == 0.0 and list(d.feasible) == [False, True, False]
    d = comp.compose(u, w, o, "consistent", buffer=None)
    assert d.u == 0.5 and np.allclose(d.cost, [4.0, 0.5, 0.2])
    assert comp.compose(u, w, None, "text").u == -0.5


# ------------------------------------------------------------------ geometry and theory

def test_first_contact_on_known_segments():
    """Linear relative motion: head-on from 1 m to -1 m with radius 0.1 touches at 0.45; a miss
    at 0.2 m offset; a start inside touches at 0."""
    tau = first_contact(np.array([[1.0, 0.0], [1.0, 0.2], [0.05, 0.0]]),
                        np.array([[-1.0, 0.0], [-1.0, 0.2], [1.0, 0.0]]), 0.1)
    assert tau[0] == pytest.approx(0.45) and math.isnan(tau[1]) and tau[2] == 0.0
    path = np.array([[0.0, 0.0], [0.5, 0.0], [1.0, 0.0]])
    got = swept_contact(path, np.array([[0.8, 0.05], [0.3, 0.3]]), np.array([[0.8, 0.05], [0.3, 0.3]]), 0.1)
    assert got[0] == pytest.approx((0.8 - math.sqrt(0.1 ** 2 - 0.05 ** 2)) / 1.0) and math.isnan(got[1])


def test_swept_check_follows_the_arc_not_the_chord():
    """A turning step (u = 0.5, v = 0.1, 2 s: a 1 rad arc of radius 0.2) passes 0.095 m from an
    obstacle outside the arc's middle: the chord alone misses it (0.12 m), 16 arc points find it."""
    from dubins_nav.kinematics import arc_step

    centre = np.array([0.0, 0.2])
    mid = centre + 0.2 * np.array([math.sin(0.5), -math.cos(0.5)])
    obstacle = (centre + (mid - centre) * (0.2 + 0.095) / 0.2)[None]
    for s, hit in ((1, False), (16, True)):
        f = np.arange(s + 1) / s
        x, y, _ = arc_step(0.0, 0.0, 0.0, 0.1, 0.5, 2.0 * f)
        tau = swept_contact(np.column_stack([x, y]), obstacle, obstacle, 0.1)[0]
        assert (not math.isnan(tau)) == hit


@pytest.mark.slow
@pytest.mark.parametrize("length", [2.0, 5.0])
def test_straight_flight_among_static_discs_matches_the_stadium_area(tabs, length):
    """Static obstacles of radius d uniform at density lambda, a straight flight of length L:
    P(no collision) = exp(-lambda (2 d L + pi d^2)) (no clear start: overlapping at t = 0 is a
    collision). 3000 runs; tolerance 4 binomial standard deviations (0.035)."""
    runs = 3000
    cfg = _scenario(tabs, 8, controller="none", obstacle_sigma=0.0, wind=0.0,
                    waypoint={"x": 1000.0, "y": 1000.0},
                    random={"count": 400, "area": {"x": [-10, 10], "y": [-10, 10]}, "clear_start": False,
                            "waypoint": False},
                    timing={"sample_time": 2.0, "max_time": length / 0.1})
    rows = montecarlo.run_many(ob.run_one, cfg, runs, seed=11, workers=1)
    free = np.mean([r["outcome"] != "collided" for r in rows])
    expect = theory.no_collision_straight(400 / 400.0, 0.1, length)
    sd = math.sqrt(expect * (1 - expect) / runs)
    assert abs(free - expect) < 4 * sd, (free, expect, sd)


def test_8_44_and_the_speed_ratio_from_the_text():
    """(8.43): alpha = 0.67 for sigma_o = 0.038, v = 0.1, DT = 0.5 (the text: ~0.7); v12 = v (1 +
    alpha) = 0.167 (the text: 0.17). (8.44) with the text's 0.17: 4.34, 8.67, 17.35 % (printed
    4.4, 8.7, 17.4)."""
    assert theory.speed_ratio(0.038, 0.1, 0.5) == pytest.approx(0.6735, abs=1e-4)
    assert theory.relative_speed(0.038, 0.1, 0.5) == pytest.approx(0.1674, abs=1e-4)
    p = [theory.collision_8_44(n, 400.0, 0.05, 0.1, 0.17, 0.5) for n in (100, 200, 400)]
    assert np.allclose(p, [0.04337, 0.08674, 0.17349], atol=5e-5)


# ------------------------------------------------------------------ scenarios

def test_stationary_obstacle_on_the_waypoint_is_circled_not_hit(tabs):
    """Fig. 5.6: with (5.38) the vehicle circles the obstacle sitting on the waypoint at a
    distance, for the whole 60 s: no collision, distance kept between 0.2 and 1 m after 20 s."""
    cfg = _scenario(tabs, 5, vehicle={"x": 0, "y": 0, "heading": 0}, waypoint={"x": 1.0, "y": 0.0},
                    obstacles=[{"x": 1.0, "y": 0.0}], obstacle_sigma=0.0, wind=0.0,
                    timing={"sample_time": 0.1, "max_time": 60.0})
    res = ob.run(cfg, np.random.SeedSequence(0), record=True)
    assert res.summary["outcome"] == "timeout"
    b = [(r["time"], r["x"], r["y"]) for r in res.series.rows if r["agent"] == "B"]
    late = np.array([(x, y) for t, x, y in b if t >= 20.0])
    dist = np.hypot(late[:, 0] - 1.0, late[:, 1])
    assert dist.min() > 0.2 and dist.max() < 1.0


def test_brownian_obstacle_between_vehicle_and_waypoint_is_passed(tabs):
    """Fig. 5.5: the vehicle reaches the waypoint 1.2 m ahead past the obstacle on its path."""
    cfg = _scenario(tabs, 5, waypoint={"x": 1.2, "y": 0.0}, obstacles=[{"x": 0.55, "y": 0.03}],
                    obstacle_sigma=0.039, wind=0.0, timing={"sample_time": 0.1, "max_time": 120.0})
    res = ob.run(cfg, np.random.SeedSequence(0))
    assert res.summary["outcome"] == "reached" and res.summary["min_distance"] > 0.1


def _study(tabs, **over):
    base = dict(buffer=1000.0, waypoint={"sigma": 0.001},
                random={"count": 40, "area": {"x": [-4, 4], "y": [-4, 4]}},
                reference={"enabled": True}, timing={"sample_time": 0.5, "max_time": 60.0})
    base.update(over)
    return _scenario(tabs, 8, **base)


@pytest.mark.slow
def test_seeded_20_run_study_reproduces_exactly(tabs):
    """The same master seed gives the same 20 rows, in one process or two workers."""
    cfg = _study(tabs)
    a = montecarlo.run_many(ob.run_one, cfg, 20, seed=5, workers=1)
    b = montecarlo.run_many(ob.run_one, cfg, 20, seed=5, workers=1)
    c = montecarlo.run_many(ob.run_one, cfg, 20, seed=5, workers=2)
    assert a == b == c
    assert {r["outcome"] for r in a} <= set(ob.OUTCOMES)


def test_culling_changes_nothing_but_speed(tabs):
    """kd-tree, scan and no culling (every obstacle evaluated, the far ones at their far-field
    value) give identical runs."""
    rows = {m: montecarlo.run_many(ob.run_one, _study(tabs, culling=m), 4, seed=9, workers=1)
            for m in ("kdtree", "scan", "none")}
    assert rows["kdtree"] == rows["scan"] == rows["none"]


def test_bad_scenario_key_is_one_line_naming_the_key(tmp_path, cli_here):
    bad = tmp_path / "bad.yaml"
    bad.write_text("scenario: obstacles\nwaypoint_table: x.h5\nobstacle_table: y.h5\nrandom: {count: -1}\n")
    p = cli_here("simulate", "obstacles", str(bad), "-o", str(tmp_path / "out"))
    assert p.returncode == 2 and "random.count" in p.stderr and len(p.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_cli_study_and_fig_8_5(tabs, tmp_path):
    """`simulate obstacles --runs` for two N, then `figures collisions`: one CSV row per N with the
    outcome counts adding up to the runs, rates inside their intervals, and the PNG."""
    import csv

    from conftest import cli

    cfg = tmp_path / "study.yaml"
    cfg.write_text(f"""scenario: obstacles
waypoint_table: {tabs['ch8_waypoint_wind']}
obstacle_table: {tabs['ch8_obstacle_safe']}
buffer: 1000.0
random: {{count: 10, area: {{x: [-3, 3], y: [-3, 3]}}}}
reference: {{enabled: true}}
timing: {{sample_time: 0.5, max_time: 40.0}}
""")
    dirs = []
    for n in (10, 40):
        out = tmp_path / f"N{n}"
        p = cli("simulate", "obstacles", str(cfg), "--runs", "6", "--workers", "1", "--set", f"random.count={n}",
                "-o", str(out), "-q")
        assert p.returncode == 0, p.stderr
        dirs.append(str(out))
    png, table = tmp_path / "fig.png", tmp_path / "c.csv"
    p = cli("figures", "collisions", *dirs, "-o", str(png), "--csv", str(table))
    assert p.returncode == 0, p.stderr
    rows = list(csv.DictReader(open(table)))
    assert [int(r["N"]) for r in rows] == [10, 40]
    for r, folder in zip(rows, dirs):
        assert int(r["reached"]) + int(r["collided"]) + int(r["timeout"]) == int(r["runs"]) == 6
        for key in ("p_controlled", "p_no_control"):
            assert float(r[f"{key}_lo"]) - 1e-12 <= float(r[key]) <= float(r[f"{key}_hi"]) + 1e-12
        # the CSV's rates are the study's own runs counted
        runs = list(csv.DictReader(open(f"{folder}/summary.csv")))
        assert float(r["p_controlled"]) == pytest.approx(sum(x["outcome"] == "collided" for x in runs) / 6)
        assert float(r["p_no_control"]) == pytest.approx(sum(x["reference_outcome"] == "collided" for x in runs) / 6)
        assert float(r["p_8_44"]) == pytest.approx(float(runs[0]["p_8_44"]))
    # the chart: its (8.44) bars (orange, proportional to N) four times as tall at N = 40 as at N = 10
    _assert_orange_bars_scale(png, float(rows[1]["p_8_44"]) / float(rows[0]["p_8_44"]))


def _assert_orange_bars_scale(png, ratio):
    """The two tallest orange column groups of the bar axes (the legend's patch is a short one)
    stand in the height ratio ``ratio`` (within 10%), the taller one on the right."""
    from conftest import png_pixels

    img = png_pixels(png)
    orange = (np.abs(img - np.array([1.0, 0.498, 0.055])).max(axis=2) <= 0.03)
    left = orange[:, : img.shape[1] // 2]                    # the bar axes fill the left half
    height = left.sum(axis=0)
    cols = np.flatnonzero(height)
    groups = np.split(cols, np.flatnonzero(np.diff(cols) > 1) + 1)
    bars = sorted(groups, key=lambda g: -height[g].max())[:2]
    assert len(bars) == 2, len(groups)
    (a, b) = sorted(bars, key=lambda g: g[0])
    ha, hb = height[a].max(), height[b].max()
    assert hb == pytest.approx(ratio * ha, rel=0.1), (ha, hb, ratio)
