"""Chapter 10's urban scenario: reproducible study, series consistent with the geometry."""

import csv

import numpy as np
import pytest
import yaml

from conftest import ROOT, cli
from dubins_nav import config, sim
from dubins_nav.geometry import Building, BuildingConfig, compute_shadows
from dubins_nav.sim import montecarlo, urban
from dubins_nav.sim.urban import study, world


def load(name, tracking_tables, *sets):
    shadow, orbit = tracking_tables
    cfg, _ = config.load_as(ROOT / "configs" / name, [f"avoid_table={shadow}", f"orbit_table={orbit}", *sets],
                            "scenario", sim.registry(), "urban")
    return cfg


def test_the_chapter_10_configs_share_one_environment():
    lists = [yaml.safe_load((ROOT / "configs" / n).read_text())["buildings"]
             for n in ("ch10_urban.yaml", "ch10_fig10.6.yaml", "ch10_fig10.7.yaml")]
    assert len(lists[0]) == 11 and lists[0] == lists[1] == lists[2]


def test_target_drives_the_path_at_its_speed(tracking_tables):
    cfg = load("ch10_fig10.7.yaml", tracking_tables)
    track = world.target_track(cfg, 500, np.random.default_rng(0))
    # 4.5 m/s for 50 s = 225 m: 200 m east to the corner (0, 0), then 25 m north
    assert np.allclose(track[0], [-200.0, 0.0]) and np.allclose(track[500], [0.0, 25.0])
    assert world.duration(cfg) == pytest.approx(710.0 / 4.5)


def test_seeded_study_is_the_same_with_one_and_two_workers(tracking_tables):
    cfg = load("ch10_fig10.7.yaml", tracking_tables, "timing.max_time=4", "count=[1, 3]")
    one = montecarlo.run_many(urban.run_one, cfg, 4, seed=11, workers=1)
    two = montecarlo.run_many(urban.run_one, cfg, 4, seed=11, workers=2)
    assert one == two
    assert [r["buildings"] for r in one] == [1, 3, 1, 3]
    assert len({r["used"] for r in one}) > 1 and len({r["start_x"] for r in one}) == 4
    rows = study.study_rows(one)
    assert {(r["buildings"], r["controller"]) for r in rows} >= {(1, "orbit"), (3, "avoid")}


def test_single_run_series_flags_agree_with_the_geometry(tracking_tables, tmp_path):
    shadow, orbit = tracking_tables
    out = tmp_path / "run"
    p = cli("simulate", "urban", "configs/ch10_fig10.5.yaml", "--set", f"avoid_table={shadow}",
            "--set", f"orbit_table={orbit}", "--set", "timing.max_time=20", "-o", str(out), "-q")
    assert p.returncode == 0, p.stderr
    assert {"series.csv", "snapshots.png", "shadows.png", "series.png", "summary.csv"} <= {f.name for f in out.iterdir()}
    rows = list(csv.DictReader(open(out / "series.csv")))
    cfg = yaml.safe_load((ROOT / "configs/ch10_fig10.5.yaml").read_text())
    b = Building.from_config(config.build(BuildingConfig, cfg["buildings"][0], "test"))
    s = compute_shadows([b.points(80.0, 10.0)], (0.0, 0.0), 80.0)
    uav = [r for r in rows if r["agent"] in ("orbit", "avoid")]
    assert len(uav) == 2 * 200
    pts = np.array([[float(r["x"]), float(r["y"])] for r in uav])
    flags = np.array([int(r["in_shadow"]) for r in uav], dtype=bool)
    assert np.array_equal(s.contains(pts), flags)
    summary = next(csv.DictReader(open(out / "summary.csv")))
    orbit_rows = [r for r in uav if r["agent"] == "orbit"]
    pct = 100 * np.mean([int(r["in_shadow"]) for r in orbit_rows])
    assert float(summary["shadow_pct_orbit"]) == pytest.approx(pct)


def test_bad_urban_config_names_the_key(tracking_tables, tmp_path):
    shadow, orbit = tracking_tables
    p = cli("simulate", "urban", "configs/ch10_fig10.6.yaml", "--set", f"avoid_table={shadow}", "--set",
            f"orbit_table={orbit}", "--set", "count=[9]", "-o", str(tmp_path / "x"))
    assert p.returncode == 2
    assert "count: expected building counts between 1 and 8" in p.stderr and not (tmp_path / "x").exists()
