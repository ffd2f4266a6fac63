"""The command line as a user types it: bad inputs fail cleanly, good ones write a table."""

import subprocess
import sys

import pytest

from conftest import ROOT, SMALL_INSPECTION, cli

CFG = str(ROOT / "configs/ch9_inspection.yaml")


def _sets(*pairs):
    out = []
    for p in pairs:
        out += ["--set", p]
    return out


BAD = [
    # (id, args relative to tmp dir, text the message must contain)
    ("missing-file", ["solve", "inspection", "{tmp}/nope.yaml"], "nope.yaml: no such file"),
    ("not-yaml", ["solve", "inspection", "{tmp}/bad.yaml"], "not valid YAML"),
    ("unknown-key", ["solve", "inspection", CFG, *_sets("model.v_blu=0.1")], "model.v_blu: unknown key"),
    ("wrong-type", ["solve", "inspection", CFG, *_sets("grid.r.points=many")], "grid.r.points"),
    ("negative-speed", ["solve", "inspection", CFG, *_sets("model.v_blue=-0.1")], "model.v_blue"),
    ("zero-tolerance", ["solve", "inspection", CFG, *_sets("solver.tol=0")], "solver.tol"),
    ("negative-tolerance", ["solve", "inspection", CFG, *_sets("solver.tol=-1e-6")], "solver.tol"),
    ("empty-grid", ["solve", "inspection", CFG, *_sets("grid.r.points=0")], "grid.r.points"),
    ("tail-larger-than-grid", ["solve", "inspection", CFG, *_sets("model.tail.r_max=5")], "model.tail.r_max"),
    ("red-faster-than-blue", ["solve", "inspection", CFG, *_sets("model.v_red=0.2")], "model.v_red"),
    ("angle-step-not-dividing", ["solve", "inspection", CFG, *_sets("grid.phi.step=7*deg")], "grid.phi.step"),
    ("empty-controls", ["solve", "inspection", CFG, *_sets("model.controls=[]")], "model.controls"),
    ("bad-expression", ["solve", "inspection", CFG, *_sets("model.sigma_red=__import__('os')")], "model.sigma_red"),
    ("wrong-problem", ["solve", "inspection", "{tmp}/other.yaml"], "problem"),
    ("set-without-equals", ["solve", "inspection", CFG, "--set", "grid.r.points"], "expected KEY=VALUE"),
    ("output-is-directory", ["solve", "inspection", CFG, "-o", "{tmp}"], "is a directory"),
    ("unwritable-output", ["solve", "inspection", CFG, "-o", "{tmp}/afile/t.h5"], "cannot write"),
    ("grid-too-large", ["solve", "inspection", CFG, *_sets("grid.r.points=20000", "grid.alpha.step=0.25*deg")], "GiB"),
    ("table-not-hdf5", ["tables", "info", "{tmp}/bad.yaml"], "not an HDF5 file"),
]


@pytest.mark.parametrize("case", BAD, ids=[c[0] for c in BAD])
def test_bad_input_exits_2_with_one_clear_line_and_writes_nothing(tmp_path, case):
    _, args, needle = case
    (tmp_path / "bad.yaml").write_text("model: [unclosed\n")
    (tmp_path / "other.yaml").write_text("problem: tailchase\n")
    (tmp_path / "afile").write_text("I am a file")
    before = sorted(p.name for p in tmp_path.iterdir())
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    out = tmp_path / "out.h5"
    if "-o" not in args and args[0] == "solve":
        args += ["-o", str(out)]
    res = cli(*args)
    assert res.returncode == 2, res.stderr
    assert "Traceback" not in res.stderr
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0], res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_help_and_version_do_not_import_the_heavy_modules():
    code = ("import sys, dubins_nav.cli.main as m; "
            "print(','.join(x for x in ('numba', 'h5py', 'matplotlib') if x in sys.modules))")
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert res.stdout.strip() == ""
    res = cli("--version")
    assert res.returncode == 0 and res.stdout.startswith("dubins-nav ")
    res = cli("solve", "inspection", "--help")
    assert res.returncode == 0 and "--set" in res.stdout and "--threads" in res.stdout


def test_solve_writes_a_table_that_info_and_figures_read(tmp_path):
    out = tmp_path / "small.h5"
    res = cli("solve", "inspection", CFG, "-o", str(out), "--quiet", "--threads", "1", *_sets(*SMALL_INSPECTION))
    assert res.returncode == 0, res.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["small.h5"]
    info = cli("tables", "info", str(out))
    assert info.returncode == 0
    for text in ("inspection table", "value", "hazard", "converged", "min_nonzero_time", "grid.r.points", "24"):
        assert text in info.stdout, text
    png = tmp_path / "map.png"
    fig = cli("figures", "time-map", str(out), "-o", str(png))
    assert fig.returncode == 0, fig.stderr
    assert png.stat().st_size > 10_000 and png.with_suffix(".csv").exists()

    from dubins_nav.tables import Table

    t = Table(out)
    assert "points: 24" in t.attrs["config_yaml"]  # the effective config, overrides applied
    assert "grid.r.points=24" in t.attrs["overrides"]
