"""Team inspection (chapters 6 and 9): N blues, M stochastic reds, min-max assignment, rule (9.27).

Runs use a small inspection table (tests/conftest.py's SMALL_INSPECTION, 24 x 24 x 24 cells, solved once
here) and short fixed-seed runs.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import cli


@pytest.fixture(scope="module")
def small_table(tmp_path_factory, small_inspection):
    """The small inspection table written as a file, as `dubins-nav solve inspection` writes it."""
    from dubins_nav import tables
    from dubins_nav.problems import inspection
    from dubins_nav.progress import SweepProgress

    cfg, effective = small_inspection
    path = tmp_path_factory.mktemp("team") / "small_inspection.h5"
    tables.write(path, inspection.solve(cfg, SweepProgress(quiet=True)), effective)
    return path


def team_config(table, tmp_path, **over):
    """A 2-blue / 3-red scenario inside the small table's range (R_max = 1.2), as a YAML file."""
    import yaml

    data = {"scenario": "inspection", "table": str(table),
            "blues": [{"x": 0.0, "y": 0.2, "heading": 0.0}, {"x": 0.0, "y": -0.2, "heading": 0.0}],
            "reds": [{"x": 0.7, "y": 0.35, "heading": 0.3}, {"x": 0.8, "y": -0.3, "heading": -0.4},
                     {"x": 0.5, "y": 0.0, "heading": 0.7}],
            "timing": {"sample_time": 0.1, "max_time": 600.0}}
    data.update(over)
    path = tmp_path / "team.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def load(path, *sets):
    from dubins_nav import config, sim

    cfg, _ = config.load_as(path, list(sets), "scenario", sim.registry(), "inspection")
    return cfg


def seeds(n, master=11):
    from dubins_nav.sim.montecarlo import run_seeds

    return run_seeds(master, n)


def red_rows(result, mode):
    return [(r["time"], r["agent"], r["x"], r["y"], r["heading"]) for r in result.series.rows
            if r["mode"] == mode and r["agent"].startswith("R")]


# ---------------------------------------------------------------- pure pieces

def test_inspections_detects_alive_reds_in_the_tail_sector():
    """(9.7): a red is inspected when some blue is in its tail sector; inspected reds are skipped; with
    ``allowed`` only the permitted pairs count; the lowest-numbered blue inside is named."""
    from dubins_nav.problems.relative import Sector
    from dubins_nav.sim.inspection.loop import inspections

    sector = Sector(-np.inf, 0.05, math.radians(10), math.radians(20))
    rel = np.array([[[0.04, 0.0, 0.1], [0.5, 0.0, 0.0], [0.03, 0.5, 0.0]],     # B1: in R1's tail; R3 at wrong bearing
                    [[0.02, 0.05, -0.2], [0.05, -0.17, 0.34], [1.0, 0.0, 0.0]]])  # B2: in R1's and R2's tails
    alive = np.array([True, True, True])
    assert inspections(rel, sector, alive) == [(0, 0), (1, 1)]
    assert inspections(rel, sector, np.array([False, True, True])) == [(1, 1)]
    allowed = np.array([[False, False, False], [True, False, False]])
    assert inspections(rel, sector, alive, allowed) == [(0, 1)]


def test_switch_bound_is_the_geometric_limit_of_the_rule():
    """Each switch multiplies C(tau^s) by at most 1 - p and switching stops at C_: at most
    ceil(log(C0 / C_) / -log(1 - p)) switches between two inspections."""
    from dubins_nav.sim.inspection.loop import switch_bound

    assert switch_bound(100.0, 1.0, 0.05) == 90  # log(100) / 0.051293 = 89.78
    assert switch_bound(1.0, 1.0, 0.05) == 0 and switch_bound(0.5, 1.0, 0.05) == 0
    assert switch_bound(60.0, 0.3705, 0.05) == 100
    assert switch_bound(10.0, 0.0, 0.05) == math.inf


def test_blues_near_the_tail_row_steer_in(small_table):
    """The tail sector is the grid's first row (terminal cells, no control stored there): a blue just
    outside the continuous sector but on that row still gets a turn from table_control that keeps it
    behind the red, not the stored placeholder (the first control, -0.5 rad/s)."""
    from dubins_nav.control.lookahead import table_control
    from dubins_nav.control.roles import load_role_table

    tbl = load_role_table(small_table, "/")
    ax = tbl.grid.axes[0]
    assert np.all(tbl.control[0] == tbl.role.model.controls[0])  # the placeholder
    rel = np.array([[ax.lo + 0.3 * ax.step, 0.0, 0.0]])  # right behind, aligned, r just above r_max
    assert tbl.target[tbl.grid.nearest(rel)].all()
    assert table_control(tbl, rel)[0] == 0.0


# ---------------------------------------------------------------- runs

def test_sequential_and_dynamic_see_the_same_red_trajectories(small_table, tmp_path):
    """Common random numbers: in one run both modes read identical red poses at every step (also after a
    red is inspected), and a mode run alone gives exactly what it gives beside the other."""
    from dubins_nav.sim import inspection

    cfg = load(team_config(small_table, tmp_path))
    s = seeds(1)[0]
    both = inspection.run(cfg, s, record=True)
    seq, dyn = red_rows(both, "sequential"), red_rows(both, "dynamic")
    n = min(len(seq), len(dyn))
    assert n > 300 and seq[:n] == dyn[:n]
    alone = inspection.run(load(team_config(small_table, tmp_path, modes=["dynamic"])), s, record=True)
    assert red_rows(alone, "dynamic") == dyn
    assert {k: v for k, v in alone.summary.items() if k.startswith("dynamic_")} == \
        {k: v for k, v in both.summary.items() if k.startswith("dynamic_")}
    # inspected reds keep moving (their noise is drawn at every step)
    first = both.summary["sequential_red1"]
    t1 = both.summary["sequential_t1"]
    after = [r for r in seq if r[1] == first and r[0] > t1]
    assert len(after) > 10 and len({(x, y) for _, _, x, y, _ in after}) == len(after)


@pytest.mark.parametrize("over", [{"p": 0.999999}, {"threshold": 1.0e6}], ids=["p-near-1", "threshold-above-all"])
def test_dynamic_with_a_rule_that_never_fires_is_sequential(small_table, tmp_path, over):
    """With p -> 1 no improvement passes (9.27), and with C_ above every cost switching has stopped
    (section 9.5): either way dynamic must reproduce sequential exactly on the same reds."""
    from dubins_nav.sim import inspection

    base = load(team_config(small_table, tmp_path))
    cfg = load(team_config(small_table, tmp_path, **over))
    for s in (seeds(2, master=7)[1], seeds(1, master=8)[0]):  # runs in which p = 0.05 switches
        assert inspection.run_one(base, 0, s)["dynamic_switches"] >= 1
        row = inspection.run_one(cfg, 0, s)
        assert row["dynamic_switches"] == 0
        assert {k[11:]: v for k, v in row.items() if k.startswith("sequential_")} == \
            {k[8:]: v for k, v in row.items() if k.startswith("dynamic_")}


@pytest.mark.slow
def test_seeded_runs_reproduce_exactly_in_process_and_in_workers(small_table, tmp_path):
    """The same (config, seed) gives the same summary row, in this process or in worker processes;
    other seeds give other reds."""
    from dubins_nav.sim import inspection
    from dubins_nav.sim.montecarlo import run_many

    cfg = load(team_config(small_table, tmp_path))
    s = seeds(3)
    a = [inspection.run_one(cfg, i, x) for i, x in enumerate(s)]
    assert a == [inspection.run_one(cfg, i, x) for i, x in enumerate(s)]
    assert len({r["sequential_time"] for r in a}) > 1
    assert run_many(inspection.run_one, cfg, 3, 11, workers=2) == a


@pytest.mark.slow
def test_switches_obey_the_rule_and_stay_finite_on_long_runs(small_table, tmp_path):
    """Every recorded switch improves min{C_k(t), C_k(tau^s)} by at least p and happens only above the
    threshold C_ (9.27), C(tau^s) falls by the factor (1 - p) from switch to switch, and the number of
    switches between two inspections stays within the geometric bound. Runs with noisier reds and a
    smaller p (so that switches are frequent) and long time limits; all complete."""
    from dubins_nav.control.roles import load_role_table
    from dubins_nav.sim import inspection
    from dubins_nav.sim.inspection import loop, world

    cfg = load(team_config(small_table, tmp_path, red_sigma=0.3, p=0.02,
                           timing={"sample_time": 0.1, "max_time": 3000.0}))
    from dubins_nav.tables import Table

    thr = world.threshold_of(cfg, load_role_table(small_table, "/"))
    assert thr == pytest.approx(Table(small_table).attrs["min_nonzero_time"], rel=1e-6) and thr > 0
    total, worst = 0, 0
    for s in seeds(12, master=2024):
        res = inspection.run(cfg, s)
        sm, ev = res.summary, res.meta["events"]["dynamic"]
        assert sm["dynamic_outcome"] == "complete" and sm["sequential_outcome"] == "complete"
        starts = [sm["dynamic_cost0"]] + [sm[f"dynamic_cost{k}"] for k in (1, 2)]
        for k in range(3):
            sw = [e for e in ev["switches"] if e["interval"] == k + 1]
            assert len(sw) == sm[f"dynamic_switches{k + 1}"] <= loop.switch_bound(starts[k], thr, cfg.p)
            prev = starts[k]
            for e in sw:
                assert e["improvement"] >= cfg.p and e["cost_at_switch"] > thr
                assert e["improvement"] == pytest.approx(
                    (min(e["cost_now"], e["cost_at_switch"]) - e["new_cost"]) / min(e["cost_now"], e["cost_at_switch"]))
                assert e["cost_at_switch"] == prev and e["new_cost"] <= (1 - cfg.p) * prev
                prev = e["new_cost"]
        total += sm["dynamic_switches"]
        worst = max(worst, sm["dynamic_max_switches"])
        assert sm["sequential_switches"] == 0
    assert total >= 5, total  # the rule is exercised
    print(f"max switches between two inspections: {worst} ({total} switches in 12 runs)")


def test_inspection_order_and_times_are_consistent(small_table, tmp_path):
    """Summary columns: M distinct reds inspected at non-decreasing times, the last one the run's time;
    the cost after inspection k is the fresh min-max cost (9.20) of the reds left (finite, > 0)."""
    from dubins_nav.sim import inspection

    cfg = load(team_config(small_table, tmp_path))
    row = inspection.run_one(cfg, 0, seeds(1, master=3)[0])
    for md in ("sequential", "dynamic"):
        t = [row[f"{md}_t{k}"] for k in (1, 2, 3)]
        assert t == sorted(t) and row[f"{md}_time"] == t[-1] and row[f"{md}_outcome"] == "complete"
        assert sorted(row[f"{md}_red{k}"] for k in (1, 2, 3)) == ["R1", "R2", "R3"]
        assert all(0 < row[f"{md}_cost{k}"] < math.inf for k in (0, 1, 2))


# ---------------------------------------------------------------- statistics

def test_study_stats_on_known_rows():
    """Means, std, max, the count over 700 s, and the paired difference, on hand-made rows."""
    from dubins_nav.sim.inspection.study import study_stats

    seq = [100.0, 200.0, 800.0, 90.0]
    dyn = [100.0, 150.0, 300.0, 95.0]
    rows = [{"run": i, "outcome": "complete", "time": s, "blues": 3, "reds": 2, "sequential_time": s,
             "dynamic_time": d, "sequential_outcome": "complete", "dynamic_outcome": "complete",
             "sequential_cost1": 10.0 + i, "dynamic_cost1": 10.0, "sequential_switches": 0,
             "dynamic_switches": int(i % 2), "sequential_max_switches": 0, "dynamic_max_switches": int(i % 2)}
            for i, (s, d) in enumerate(zip(seq, dyn))]
    st = {r["metric"]: r for r in study_stats(rows, 700.0)}
    assert st["sequential: mean time to inspect all (s)"]["value"] == pytest.approx(297.5)
    assert st["sequential: std time (s)"]["value"] == pytest.approx(np.std(seq, ddof=1))
    assert st["sequential: max time (s)"]["value"] == 800.0
    assert st["sequential: runs over 700 s"]["value"] == 1 and st["dynamic: runs over 700 s"]["value"] == 0
    assert st["sequential: mean time, runs <= 700 s (s)"]["value"] == pytest.approx(130.0)
    d = st["dynamic - sequential: mean time difference (s)"]
    assert d["value"] == pytest.approx(-136.25) and d["lo"] < d["value"] < d["hi"]
    assert st["dynamic faster than sequential (fraction)"]["value"] == 0.5
    assert st["dynamic switched at least once (fraction)"]["value"] == 0.5
    assert st["sequential: mean time, runs where dynamic switched (s)"]["value"] == pytest.approx(145.0)
    assert st["sequential: expected time left after inspection 1 (s)"]["value"] == pytest.approx(11.5)


# ---------------------------------------------------------------- the command line

@pytest.mark.slow
def test_simulate_inspection_cli_single_run_and_study(small_table, tmp_path):
    """`simulate inspection` writes the series, summary and plots of one run, and with --runs the
    summary rows (both modes' columns), the statistics and the histograms."""
    cfg = team_config(small_table, tmp_path)
    res = cli("simulate", "inspection", str(cfg), "-o", str(tmp_path / "one"), "--seed", "4", "-q")
    assert res.returncode == 0, res.stderr
    names = sorted(p.name for p in (tmp_path / "one").iterdir())
    assert {"series.csv", "summary.csv", "run.json", "trajectories_dynamic.png", "assignment_dynamic.png",
            "trajectories_sequential.png", "assignment_sequential.png"} <= set(names)
    res = cli("simulate", "inspection", str(cfg), "-o", str(tmp_path / "many"), "--runs", "3", "--workers", "1", "-q")
    assert res.returncode == 0, res.stderr
    import csv

    rows = list(csv.DictReader(open(tmp_path / "many" / "summary.csv")))
    assert len(rows) == 3 and "sequential_time" in rows[0] and "dynamic_switches" in rows[0]
    agg = {r["metric"]: r for r in csv.DictReader(open(tmp_path / "many" / "aggregate.csv"))}
    assert float(agg["sequential: mean time to inspect all (s)"]["value"]) == pytest.approx(
        np.mean([float(r["sequential_time"]) for r in rows]), rel=1e-6)
    # the histograms' CSV (beside study.png): each mode's counts are its runs' times binned
    from conftest import png_pixels

    hist = np.loadtxt(tmp_path / "many" / "study.csv", delimiter=",", skiprows=1, ndmin=2)
    names = open(tmp_path / "many" / "study.csv").readline().strip().split(",")
    bins = np.r_[hist[:, names.index("bin_lo")], hist[-1, names.index("bin_hi")]]
    for mode in ("sequential", "dynamic"):
        times = np.array([float(r[f"{mode}_time"]) for r in rows])
        counts = hist[:, names.index(f"{mode}_time_runs")]
        assert np.array_equal(counts, np.histogram(times[times <= 700.0], bins=bins)[0])
        assert counts.sum() + (times > 700.0).sum() == 3
    assert png_pixels(tmp_path / "many" / "study.png").shape[:2] == (int(4.2 * 130), 11 * 130)


@pytest.mark.parametrize("over, key, needle", [
    ({"p": 1.5}, "p", "got 1.5; expected a value > 0 and < 1"),
    ({"modes": ["dynamic", "dynamic"]}, "modes", "each mode at most once"),
    ({"modes": ["greedy"]}, "modes[0]", "expected one of 'sequential', 'dynamic'"),
    ({"reds": []}, "reds", "empty list"),
    ({"threshold": -1}, "threshold", "expected a value >= 0"),
    ({"inspect_by": "nearest"}, "inspect_by", "expected one of"),
])
def test_bad_scenario_config_names_file_and_key(small_table, tmp_path, over, key, needle):
    """Bad input is refused with the file, the dotted key and what was expected."""
    from dubins_nav.config import ConfigError

    path = team_config(small_table, tmp_path, **over)
    with pytest.raises(ConfigError) as err:
        load(path)
    assert err.value.key == key and str(path) in str(err.value) and needle in str(err.value)


def test_start_inside_a_tail_sector_is_one_clear_line(small_table, tmp_path, cli_here):
    """The CLI refuses a start already inside a tail sector: exit 2, one line naming the poses' keys."""
    cfg = team_config(small_table, tmp_path, blues=[{"x": 0.0, "y": 0.0, "heading": 0.0}],
                      reds=[{"x": 0.03, "y": 0.0, "heading": 0.0}])
    res = cli_here("simulate", "inspection", str(cfg), "-o", str(tmp_path / "out"), "-q")
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert res.returncode == 2 and len(lines) == 1, res.stderr
    assert lines[0].startswith(f"error: {cfg}: blues[0], reds[0]: B1 starts inside R1's tail sector"), lines
    assert not (tmp_path / "out").exists()
