"""The output rule, from the side of what is allowed: dubins-nav replaces what it wrote (a table, a
figure and its CSV, a simulate folder, whole), --force replaces the rest, and a refused grid is
refused before anything grid-sized is allocated."""

from __future__ import annotations

import json
import tracemalloc

import pytest

from conftest import ROOT, TINY, run_cli

DEMO = ROOT / "configs/demo"


def _sets(items):
    return [a for s in items for a in ("--set", s)]


def _solve(out, *extra):
    return run_cli("solve", "inspection", DEMO / "inspection.yaml", "-o", out, "-q", *_sets(TINY["inspection"]), *extra)


@pytest.mark.slow
def test_a_table_is_replaced_and_a_foreign_file_only_with_force(tmp_path, capsys):
    out = tmp_path / "t.h5"
    assert _solve(out) == 0
    first = out.stat().st_mtime_ns
    assert _solve(out) == 0 and out.stat().st_mtime_ns != first  # ours: replaced without a word
    notes = tmp_path / "notes.h5"
    notes.write_text("my notes")
    capsys.readouterr()
    assert _solve(notes) == 2 and "--force" in capsys.readouterr().err
    assert notes.read_text() == "my notes"
    assert _solve(notes, "--force") == 0 and notes.read_bytes()[:4] == b"\x89HDF"


def test_a_figure_replaces_its_own_png_and_csv_but_not_a_study_summary(tmp_path, tiny_tables, capsys):
    png = tmp_path / "map.png"
    assert run_cli("figures", "time-map", tiny_tables["inspection"], "-o", png) == 0
    assert png.exists() and png.with_suffix(".csv").exists()
    assert run_cli("figures", "time-map", tiny_tables["inspection"], "-o", png) == 0  # a re-plot
    (tmp_path / "summary.csv").write_text("run,outcome\n0,reached\n")
    capsys.readouterr()
    assert run_cli("figures", "time-map", tiny_tables["inspection"], "-o", tmp_path / "summary.png") == 2
    assert "summary.csv" in capsys.readouterr().err
    assert (tmp_path / "summary.csv").read_text() == "run,outcome\n0,reached\n"
    assert not (tmp_path / "summary.png").exists()


def test_a_study_over_an_older_single_run_keeps_none_of_its_files(tmp_path, tiny_tables):
    out = tmp_path / "run"
    sim = ["simulate", "duel", ROOT / "configs/ch4_duel_mc.yaml", "-o", out, "-q",
           "--set", f"table={tiny_tables['tailchase']}", "--set", "timing.max_time=5"]
    assert run_cli(*sim) == 0
    assert (out / "series.csv").exists()
    assert run_cli(*sim, "--runs", "2", "--workers", "1") == 0
    names = sorted(p.name for p in out.iterdir())
    assert "series.csv" not in names and "aggregate.csv" in names, names
    assert json.loads((out / "run.json").read_text())["runs"] == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]  # no temporary left beside it


def test_force_into_a_foreign_folder_adds_files_and_removes_nothing(tmp_path, tiny_tables):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("x")
    assert run_cli("simulate", "duel", ROOT / "configs/ch4_duel_mc.yaml", "-o", out, "-q", "--force",
                   "--set", f"table={tiny_tables['tailchase']}", "--set", "timing.max_time=5") == 0
    names = {p.name for p in out.iterdir()}
    assert {"thesis.tex", "run.json", "summary.csv"} <= names


def test_a_forced_folder_stays_the_users_for_every_later_run(tmp_path, tiny_tables, capsys):
    """--force promises nothing removed: the run.json it leaves lists only the new files, so a
    later run without --force is refused and one with --force again adds files, never removes."""
    out = tmp_path / "mine"
    out.mkdir()
    (out / "thesis.tex").write_text("x")
    sim = ["simulate", "duel", ROOT / "configs/ch4_duel_mc.yaml", "-o", out, "-q",
           "--set", f"table={tiny_tables['tailchase']}", "--set", "timing.max_time=5"]
    assert run_cli(*sim, "--force") == 0
    capsys.readouterr()
    assert run_cli(*sim, "--runs", "2", "--workers", "1") == 2
    assert "--force" in capsys.readouterr().err
    assert run_cli(*sim, "--runs", "2", "--workers", "1", "--force") == 0
    names = {p.name for p in out.iterdir()}
    assert {"thesis.tex", "series.csv", "aggregate.csv"} <= names  # the single run's files kept too
    assert (out / "thesis.tex").read_text() == "x"


def test_a_run_folder_the_user_added_a_file_to_is_no_longer_replaced_whole(tmp_path, tiny_tables, capsys):
    out = tmp_path / "run"
    sim = ["simulate", "duel", ROOT / "configs/ch4_duel_mc.yaml", "-o", out, "-q",
           "--set", f"table={tiny_tables['tailchase']}", "--set", "timing.max_time=5"]
    assert run_cli(*sim) == 0
    assert set(json.loads((out / "run.json").read_text())["files"]) == {p.name for p in out.iterdir()}
    assert run_cli(*sim) == 0  # only its own files: replaced whole without a word
    (out / "notes.md").write_text("mine")
    capsys.readouterr()
    assert run_cli(*sim) == 2 and "--force" in capsys.readouterr().err
    assert (out / "notes.md").read_text() == "mine"


def test_replay_of_a_late_run_is_run_k_of_the_study_without_making_the_earlier_seeds():
    from dubins_nav.sim.montecarlo import run_seed, run_seeds

    for k in (0, 5, 99):
        a, b = run_seed(7, k), run_seeds(7, 100)[k]
        assert (a.generate_state(4) == b.generate_state(4)).all()


@pytest.mark.parametrize("problem,points", [("inspection", 10 ** 6), ("tailchase", 10 ** 8),
                                            ("waypoint", 10 ** 9), ("obstacle", 10 ** 9)])
def test_a_grid_too_large_is_refused_before_any_grid_sized_allocation(tmp_path, problem, points, capsys):
    tracemalloc.start()
    try:
        code = run_cli("solve", problem, DEMO / f"{problem}.yaml", "-o", tmp_path / "t.h5", "--set",
                       f"grid.r.points={points}")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert code == 2 and "GiB" in capsys.readouterr().err
    assert peak < 20 * 2 ** 20, f"{peak / 2**20:.1f} MiB allocated before the refusal"
    assert list(tmp_path.iterdir()) == []
