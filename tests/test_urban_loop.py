"""The urban scenario's compiled step loop (``sim.urban.compiled``) against the Python loop kept as
its reference (``sim.urban.reference``), and the compiled shadow geometry (``geometry.compiled``)
against ``geometry.shadows`` (shapely / GEOS, numpy).

With nearest lookups (every shipped config) the compiled loop flies the Python loop's steps to the
bits: flags, distances, escapes, summary rows, meta and series rows, on the shipped chapter 10
configs (short runs on the demo tables of conftest.py). With ``lookup: linear`` the turn rate is
interpolated from the bearing, whose last bit differs (libm's atan2 against numpy's SIMD
arctan2), so the flights agree to a tolerance instead.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from conftest import ROOT

H, H_MIN = 80.0, 10.0


# ---------------------------------------------------------------- the shadow geometry

def _points(buildings) -> np.ndarray:
    """The (B, 8, 3) sample points of buildings given as BuildingConfig fields (dicts)."""
    from dubins_nav import config
    from dubins_nav.geometry import Building, BuildingConfig

    return np.stack([Building.from_config(config.build(BuildingConfig, b, "test")).points(H, H_MIN)
                     for b in buildings])


def _street_buildings():
    return yaml.safe_load((ROOT / "configs/ch10_urban.yaml").read_text())["buildings"]


def _targets(buildings, rng) -> np.ndarray:
    """Target positions that stress the hulls: along the chapter 10 street path; on every line of a
    footprint's edges (its images collinear: exactly for an axis-parallel edge, to rounding for a
    rotated one) and a hair beside them; on the corners; inside the footprints; at random."""
    from dubins_nav.geometry import Building, BuildingConfig

    path = np.array([[-200.0, 0.0], [0.0, 0.0], [0.0, 90.0], [120.0, 90.0], [120.0, -90.0], [0.0, -90.0]])
    out = [path[i] + np.linspace(0, 1, 60)[:, None] * (path[i + 1] - path[i]) for i in range(len(path) - 1)]
    for b in buildings:
        fp = Building.from_config(BuildingConfig(**b)).footprint
        for k in range(4):
            a, e = fp[k], fp[(k + 1) % 4]
            s = rng.uniform(-3, 4, (6, 1))
            on_line = a + s * (e - a)
            normal = np.array([e[1] - a[1], a[0] - e[0]]) / math.hypot(*(e - a))
            out += [on_line, on_line + 1e-10 * normal, on_line - 1e-7 * normal, fp[k][None]]
        out.append(fp.mean(axis=0) + rng.uniform(-5, 5, (4, 2)))
    out.append(rng.uniform(-300, 300, (300, 2)))
    out.append(np.round(rng.uniform(-300, 300, (100, 2))))
    return np.vstack(out)


@pytest.mark.parametrize("layout", ["streets", "rotated", "one"])
def test_compiled_shadows_are_the_geos_shadows_to_the_bits(layout):
    """Hull rings (start vertex and order), half-planes, obstacles and in-shadow flags, on every
    target of ``_targets``: the same arrays as compute_shadows / shadow_obstacles / in_any_shadow."""
    from dubins_nav.geometry import compiled as gc
    from dubins_nav.geometry.shadows import compute_shadows, in_any_shadow, shadow_obstacles

    rng = np.random.default_rng({"streets": 1, "rotated": 2, "one": 3}[layout])
    blds = _street_buildings()
    if layout == "rotated":
        blds = [{**b, "yaw": float(rng.uniform(-math.pi, math.pi))} for b in blds]
    elif layout == "one":
        blds = [{"x": 35.0, "y": 0.0, "width": 30.0, "length": 30.0, "height": 50.0}]
    pts = _points(blds)
    buf = np.empty((8, 2))
    placed = 0
    for T in _targets(blds, rng):
        ref = compute_shadows(pts, T, H)
        rg, got = gc.compute(pts, T, H)
        for name in ("equations", "edge_a", "edge_b", "edge_of"):
            assert np.array_equal(getattr(ref, name), getattr(got, name)), (layout, T, name)
        for spacing, reach in ((10.0, 200.0), (7.0, 60.0)):
            obs = shadow_obstacles(ref, spacing, reach)
            buf, n = gc.obstacles(rg, T[0], T[1], spacing, reach, buf)
            assert np.array_equal(obs, buf[:n]), (layout, T, spacing)
            placed += n
        P = np.vstack([rng.uniform(-400, 400, (40, 2)), obs, ref.edge_a])
        assert np.array_equal(gc.contains(rg, P, 1e-6), in_any_shadow(ref, P)), (layout, T)
        assert gc.obstacle_bound(rg, 10.0, 200.0) == _bound(ref, 10.0, 200.0)
    assert placed > 1000


def _bound(sh, spacing, radius):
    from dubins_nav.sim.urban.loop import obstacle_bound

    return obstacle_bound(sh, spacing, radius)


def test_near_cut_keeps_the_obstacles_within_range_in_order():
    """``obstacles`` with a finite ``near``: exactly the obstacles within it along both axes, in
    the order of the full list (the avoiding control sees the same ones)."""
    from dubins_nav.geometry import compiled as gc

    pts = _points(_street_buildings())
    rng = np.random.default_rng(4)
    buf = np.empty((4, 2))
    for T in rng.uniform(-150, 150, (40, 2)):
        rg, _ = gc.compute(pts, T, H)
        buf, n = gc.obstacles(rg, T[0], T[1], 10.0, 250.0, buf)
        full = buf[:n].copy()
        x, y = T + rng.uniform(-60, 60, 2)
        buf, m = gc.obstacles(rg, T[0], T[1], 10.0, 250.0, buf, x, y, 102.5)
        keep = (np.abs(full[:, 0] - x) <= 102.5) & (np.abs(full[:, 1] - y) <= 102.5)
        assert np.array_equal(buf[:m], full[keep])


# ---------------------------------------------------------------- the flight loop

# the shipped chapter 10 configs, each a short run: the single runs recorded, the study's N_B = 1..8
SHIPPED = {"fig10.4": ("ch10_urban.yaml", ["timing.max_time=60"]),
           "fig10.5": ("ch10_fig10.5.yaml", ["timing.max_time=30"]),
           "fig10.6": ("ch10_fig10.6.yaml", ["timing.max_time=60"]),
           "fig10.7": ("ch10_fig10.7.yaml", ["timing.max_time=25"])}


def _load(name, tracking_tables, *sets):
    from dubins_nav import config, sim

    shadow, orbit = tracking_tables
    cfg, _ = config.load_as(ROOT / "configs" / name, [f"avoid_table={shadow}", f"orbit_table={orbit}", *sets],
                            "scenario", sim.registry(), "urban")
    return cfg


def _worlds(cfg, runs: int, master: int = 107):
    """(used, X0, track) of the first ``runs`` runs of a study seeded ``master`` (urban.run's draws)."""
    from dubins_nav.sim.engine import child_seeds
    from dubins_nav.sim.montecarlo import run_index, run_seeds
    from dubins_nav.sim.urban import world

    for seed in run_seeds(master, runs):
        b, x, t = child_seeds(seed, 3)
        used = world.choose_buildings(cfg, run_index(seed), np.random.default_rng(b))
        track = world.target_track(cfg, cfg.steps(), np.random.default_rng(t))
        yield used, world.start_pose(cfg, track[0], np.random.default_rng(x)), track


def _same(a, b) -> bool:
    """Equal values of the same type, NaN equal to NaN."""
    if type(a) is not type(b):
        return False
    return a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b))


def _same_rows(rows_a, rows_b):
    assert len(rows_a) == len(rows_b)
    for ra, rb in zip(rows_a, rows_b):
        assert ra.keys() == rb.keys(), (ra, rb)
        assert all(_same(ra[k], rb[k]) for k in ra), (ra, rb)


@pytest.mark.parametrize("case", list(SHIPPED))
def test_urban_compiled_loop_is_the_python_loop(tracking_tables, case):
    """loop.fly (compiled) against reference.fly (Python) on a shipped config, unrecorded and
    recorded: flags, r_T and escapes to the bits, and every series row (value and type)."""
    from dubins_nav.sim.urban import loop, reference, world

    name, sets = SHIPPED[case]
    cfg = _load(name, tracking_tables, *sets)
    s = world.setup(cfg)
    modes = set()
    for used, X0, track in _worlds(cfg, 8 if case == "fig10.7" else 1):
        for record in (False, True):
            a, sa = reference.fly(cfg, s, used, X0, track, record)
            b, sb = loop.fly(cfg, s, used, X0, track, record)
            for c in cfg.controllers:
                assert np.array_equal(a["in_shadow"][c], b["in_shadow"][c]), c
                assert np.array_equal(a["r_T"][c], b["r_T"][c]), c
                assert a["escapes"][c] == b["escapes"][c], c
            assert (sa is None) == (sb is None) == (not record)
            if record:
                _same_rows(sa.rows, sb.rows)
                modes |= {(r["agent"], r["mode"]) for r in sb.rows if r["agent"] != "T"}
    # the runs went through the orbit table, the obstacles' table (but for Fig. 10.4's 60 s before
    # the buildings) and, over the study's runs, the escape (10.28)
    want = {("orbit", 0)} | ({("avoid", 1)} if case != "fig10.4" else set()) | ({("avoid", 2)} if case == "fig10.7" else set())
    assert want <= modes, modes


def test_urban_study_rows_meta_and_series_are_the_python_loops(tracking_tables, monkeypatch):
    """Fig. 10.7's study rows through montecarlo.run_one (N_B = 1..8), and a recorded run's
    summary, meta and series: the same with urban.run flying the compiled loop or the Python one."""
    from dubins_nav.sim import urban
    from dubins_nav.sim.montecarlo import run_one, run_seeds
    from dubins_nav.sim.urban import reference

    cfg = _load("ch10_fig10.7.yaml", tracking_tables, "timing.max_time=20")
    seeds = run_seeds(107, 8)
    compiled_rows = [run_one(cfg, k, s) for k, s in enumerate(seeds)]
    recorded = urban.run(cfg, seeds[5], record=True)
    monkeypatch.setattr(urban, "fly", reference.fly)
    python_rows = [run_one(cfg, k, s) for k, s in enumerate(seeds)]
    ref = urban.run(cfg, seeds[5], record=True)
    _same_rows(python_rows, compiled_rows)
    assert [r["buildings"] for r in compiled_rows] == list(range(1, 9))
    _same_rows([ref.summary], [recorded.summary])
    assert ref.meta == recorded.meta
    _same_rows(ref.series.rows, recorded.series.rows)


def test_urban_variants_are_the_python_loops(tracking_tables):
    """A Brownian target without a path flown by the avoiding UAV alone, and the orbit UAV alone
    recorded (the obstacles placed for the series only)."""
    from dubins_nav.sim.urban import loop, reference, world

    for name, sets in (("ch10_fig10.5.yaml", ["controllers=[avoid]", "target.sigma=1.5", "timing.max_time=30"]),
                       ("ch10_fig10.7.yaml", ["controllers=[orbit]", "timing.max_time=15", "spacing=7"])):
        cfg = _load(name, tracking_tables, *sets)
        s = world.setup(cfg)
        for used, X0, track in _worlds(cfg, 3):
            for record in (False, True):
                a, sa = reference.fly(cfg, s, used, X0, track, record)
                b, sb = loop.fly(cfg, s, used, X0, track, record)
                (c,) = cfg.controllers
                assert np.array_equal(a["in_shadow"][c], b["in_shadow"][c])
                assert np.array_equal(a["r_T"][c], b["r_T"][c]) and a["escapes"] == b["escapes"]
                if record:
                    _same_rows(sa.rows, sb.rows)


def test_urban_linear_lookup_agrees_to_rounding(tracking_tables):
    """``lookup: linear`` interpolates the turn rate from the bearing, one ulp apart between libm's
    atan2 (compiled) and numpy's arctan2 (Python): over 20 s the same flags, modes and escapes, the
    poses and turn rates within 1e-6 (m, rad/s)."""
    from dubins_nav.sim.urban import loop, reference, world

    cfg = _load("ch10_fig10.7.yaml", tracking_tables, "lookup=linear", "timing.max_time=20")
    s = world.setup(cfg)
    for used, X0, track in _worlds(cfg, 4):
        a, sa = reference.fly(cfg, s, used, X0, track, True)
        b, sb = loop.fly(cfg, s, used, X0, track, True)
        for c in cfg.controllers:
            assert np.array_equal(a["in_shadow"][c], b["in_shadow"][c]) and a["escapes"][c] == b["escapes"][c]
            np.testing.assert_allclose(a["r_T"][c], b["r_T"][c], rtol=0, atol=1e-6)
        assert [r["mode"] for r in sa.rows if "mode" in r] == [r["mode"] for r in sb.rows if "mode" in r]
        for key in ("x", "y", "heading", "control"):
            np.testing.assert_allclose([r[key] for r in sa.rows], [r[key] for r in sb.rows], rtol=0, atol=1e-6)


def test_urban_too_many_obstacles_is_the_python_loops_error(tracking_tables):
    """A target 1e12 m from the UAV widens the obstacles' disc past MAX_SHADOW_OBSTACLES at the
    first step: the compiled loop stops there with the Python loop's ScenarioError."""
    from dubins_nav.sim.engine import ScenarioError
    from dubins_nav.sim.urban import loop, reference, world

    cfg = _load("ch10_fig10.5.yaml", tracking_tables, "target.start=[1e12, 0]", "timing.max_time=1")
    s = world.setup(cfg)
    ((used, X0, track),) = _worlds(cfg, 1)
    with pytest.raises(ScenarioError) as want:
        reference.fly(cfg, s, used, X0, track)
    with pytest.raises(ScenarioError) as got:
        loop.fly(cfg, s, used, X0, track)
    assert str(got.value) == str(want.value) and str(got.value).startswith("spacing: ")
