"""Scenario configs against bad input: list items are bounds-checked like scalars (``key[i]``),
inputs that would make a run allocate or compute without bound are refused before it starts,
and runs that end at t = 0 either are refused (an obstacle on the start) or write valid outputs
(the waypoint at the start). Every refusal: exit 2, one ``error:`` line naming the key, no output
folder. The commands run in this process (``cli.main.run``) on tiny tables made once."""

from __future__ import annotations

import csv
from dataclasses import dataclass

import pytest

from conftest import ROOT, run_cli
from dubins_nav.config import spec

NAV_TINY = ["grid.r_w.points=8", "grid.r_o.points=8", "grid.phi_w.step=45*deg", "grid.phi_o.step=45*deg",
            "solver.coarse_levels=0"]
TRACK_TINY = ["grid.r_T.points=8", "grid.r_o.points=8", "grid.phi_T.points=8", "grid.phi_o.points=8"]
C = ROOT / "configs"


@pytest.fixture(scope="module")
def tables(tmp_path_factory, tiny_tables):
    """{name: path}: a tiny navigation table, tiny shadow and orbit tracking tables, and the
    conftest's tiny tables (waypoint, obstacle, tailchase, inspection)."""
    folder = tmp_path_factory.mktemp("scenario_tables")
    out = {k: str(v) for k, v in tiny_tables.items()}
    jobs = [("navigation", C / "demo/navigation.yaml", NAV_TINY, "navigation")]
    jobs += [(kind, C / "demo/tracking.yaml", [f"table={kind}", *TRACK_TINY], "tracking")
             for kind in ("shadow", "orbit")]
    for name, cfg, sets, problem in jobs:
        out[name] = str(folder / f"{name}.h5")
        args = ["solve", problem, cfg, "-o", out[name], "-q"]
        for s in sets:
            args += ["--set", s]
        assert run_cli(*args) == 0, name
    return out


SCENARIOS = {  # scenario -> (config, table overrides)
    "nav": ("navigation", C / "ch11_fig11.3.yaml", ["table={navigation}"]),
    "nav_study": ("navigation", C / "ch11_study.yaml", ["table={navigation}"]),
    "urban": ("urban", C / "ch10_fig10.5.yaml", ["avoid_table={shadow}", "orbit_table={orbit}"]),
    "urban_study": ("urban", C / "ch10_fig10.7.yaml", ["avoid_table={shadow}", "orbit_table={orbit}"]),
    "obstacles": ("obstacles", C / "ch8_study.yaml", ["waypoint_table={waypoint}", "obstacle_table={obstacle}"]),
    "intercept": ("intercept", C / "ch7_intercept_mc.yaml", ["table={tailchase}"]),
    "duel": ("duel", C / "ch4_duel_mc.yaml", ["table={tailchase}"]),
    "inspection": ("inspection", C / "ch9_team_2v3.yaml", ["table={inspection}"]),
}


def simulate(tables, which: str, out, sets: list[str], runs: int = 1) -> int:
    name, cfg, table_sets = SCENARIOS[which]
    args = ["simulate", name, cfg, "-o", out, "-q", "--runs", str(runs)]
    for s in [t.format(**tables) for t in table_sets] + sets:
        args += ["--set", s]
    return run_cli(*args)


def assert_refused(tables, capsys, tmp_path, which, sets, key, runs=1):
    out = tmp_path / "out"
    capsys.readouterr()
    rc = simulate(tables, which, out, sets, runs)
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.strip()]
    assert rc == 2, lines
    assert len(lines) == 1 and lines[0].startswith("error: "), lines
    assert f": {key}: " in lines[0], lines[0]
    assert not out.exists()


def _buildings(n: int) -> str:
    return "[" + ", ".join(f"{{x: {4 * i}, y: 300, width: 1, length: 1, height: 50}}" for i in range(n)) + "]"


# ---------------------------------------------------------------- list items carry the field's bounds

@dataclass(frozen=True)
class _Lists:
    flat: tuple[int, ...] = spec((1,), ge=0, le=9)
    nested: tuple[tuple[float, ...], ...] = spec(((1.0,),), gt=0)


@pytest.mark.parametrize("data, key", [({"flat": [1, -1]}, "flat[1]"), ({"flat": [10]}, "flat[0]"),
                                       ({"nested": [[1.0], [2.0, 0.0]]}, "nested[1][1]"),
                                       ({"nested": [["1e-20"]]}, "nested[0][0]")])
def test_a_bound_on_a_list_field_holds_for_every_item(data, key):
    from dubins_nav.config import ConfigError, build

    with pytest.raises(ConfigError) as exc:
        build(_Lists, data, "f.yaml")
    assert exc.value.key == key


ITEMS = [("nav_study", ["random.counts=[-1]"], "random.counts[0]", 2),
         ("nav_study", ["random.counts=[2, -3]"], "random.counts[1]", 2),
         ("urban_study", ["count=[0]"], "count[0]", 2),
         ("urban_study", ["count=[1, -2]"], "count[1]", 2),
         ("urban_study", ["use=[-1]"], "use[0]", 2),
         ("urban", ["snapshots=[0, -5]"], "snapshots[1]", 1),
         ("urban", ["shadow_times=[-1]"], "shadow_times[0]", 1)]


@pytest.mark.parametrize("which, sets, key, runs", ITEMS, ids=[" ".join(c[1]) for c in ITEMS])
def test_bad_list_items_name_the_item(tables, capsys, tmp_path, which, sets, key, runs):
    assert_refused(tables, capsys, tmp_path, which, sets, key, runs)


# ---------------------------------------------------------------- sizes bounded before allocating

LIMITS = [
    ("nav_study", ["random.counts=[20000]"], "random.counts[0]", 2),
    ("nav_study", ["random.counts=null", "random.count=100000"], "random.count", 2),
    ("nav_study", ["random.counts=[5000]", "timing.max_time=100000"], "random.counts", 2),  # 5e9 obstacle-steps
    ("nav", ["timing.max_time=100000"], "obstacles", 1),  # 24 fixed obstacles x 1e6 steps
    ("nav_study", ["search.actions=[-1, -0.8, -0.6, -0.4, -0.2, 0, 0.2, 0.4, 0.6, 0.8, 1]", "search.n_max=6"],
     "search.actions", 2),  # 1.9e6 nodes a decision
    ("nav_study", ["random.counts=[4000]"], "timing.max_time", 1),  # recorded: 601 x 4,002 series rows
    ("urban", ["spacing=0.001"], "spacing", 1),
    ("urban", ["reach=1e12"], "spacing", 1),  # the table's spacing, checked once it is open
    ("urban", ["target.start=[1e12, 0]"], "spacing", 1),  # the UAV's distance widens the disc at run time
    ("urban", [f"buildings={_buildings(501)}"], "buildings", 1),
    ("urban", [f"buildings={_buildings(100)}"], "spacing", 1),  # 100 x 135 shadow obstacles
    ("urban", ["timing.max_time=100000"], "buildings", 1),  # 1e6 building-steps
    ("urban_study", ["timing.max_time=1e5", "target.speed=1e-6"], "count", 2),
    ("obstacles", ["random.count=100000", "record_obstacles=100000"], "timing.max_time", 1),
    ("obstacles", ["timing.max_time=500000"], "timing.max_time", 1),
    ("intercept", ["random_start.count=5000"], "random_start.count", 2),
    ("intercept", ["timing.max_time=49000"], "timing.max_time", 1),
    ("duel", ["timing.max_time=49000"], "timing.max_time", 1),
    ("inspection", ["timing.max_time=100000"], "timing.max_time", 1),
]


@pytest.mark.parametrize("which, sets, key, runs", LIMITS, ids=[" ".join(s[:40] for s in c[1]) for c in LIMITS])
def test_sizes_beyond_the_machine_are_refused_first(tables, capsys, tmp_path, which, sets, key, runs):
    assert_refused(tables, capsys, tmp_path, which, sets, key, runs)


def test_config_errors_fire_before_any_table_is_read(capsys, tmp_path):
    """No table exists at these paths: the config's own bounds answer first."""
    out = tmp_path / "out"
    rc = run_cli("simulate", "navigation", C / "ch11_study.yaml", "--set", "table=/nonexistent.h5",
                 "--set", "random.counts=[3, -1]", "-o", out, "-q")
    assert rc == 2 and "random.counts[1]: got -1" in capsys.readouterr().err and not out.exists()
    rc = run_cli("simulate", "urban", C / "ch10_fig10.5.yaml", "--set", "avoid_table=/x.h5", "--set",
                 "orbit_table=/y.h5", "--set", "spacing=1e-6", "-o", out, "-q")
    assert rc == 2 and ": spacing: got 1e-06 m" in capsys.readouterr().err and not out.exists()


# ---------------------------------------------------------------- runs that end at t = 0

def test_an_obstacle_on_the_start_is_refused(tables, capsys, tmp_path):
    assert_refused(tables, capsys, tmp_path, "nav", ["vehicle.x=0.45", "vehicle.y=0.45"], "obstacles[0]")


@pytest.mark.parametrize("sets, outcome", [
    (["waypoint.x=0.0", "waypoint.y=0.75"], "reached"),  # the waypoint on the start
    (["waypoint.x=0.03", "waypoint.y=0.75"], "reached"),  # within R_min of it
])
def test_a_waypoint_at_the_start_is_reached_at_t0(tables, tmp_path, sets, outcome):
    out = tmp_path / "out"
    assert simulate(tables, "nav", out, sets) == 0
    summary = next(csv.DictReader(open(out / "summary.csv")))
    assert (summary["outcome"], float(summary["time"]), int(summary["steps"])) == (outcome, 0.0, 0)
    rows = list(csv.DictReader(open(out / "series.csv")))
    assert {"V_upper", "depth", "failed"} <= set(rows[0]) and {r["agent"] for r in rows} >= {"B", "W"}
    assert {"snapshots.png", "search.png", "run.json"} <= {p.name for p in out.iterdir()}


def test_random_obstacles_on_the_start_collide_at_t0(tables, tmp_path):
    """random.clearance 0 in a tiny area around the start: drawn obstacles overlap the UAV; the
    recorded run still writes its series and plots."""
    out = tmp_path / "out"
    sets = ["random.clearance=0", "random.counts=[200]", "random.area.x=[-1.6, -1.4]", "random.area.y=[-0.1, 0.1]",
            "compare=null"]
    assert simulate(tables, "nav_study", out, sets) == 0
    summary = next(csv.DictReader(open(out / "summary.csv")))
    assert (summary["outcome"], float(summary["time"]), int(summary["steps"])) == ("collided", 0.0, 0)
    assert {"snapshots.png", "search.png", "series.csv"} <= {p.name for p in out.iterdir()}
