"""The command line as a user types it: bad inputs fail cleanly, good ones write a table."""

import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT, SMALL_INSPECTION, cli, run_cli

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


def _bad_args(tmp_path, args):
    (tmp_path / "bad.yaml").write_text("model: [unclosed\n")
    (tmp_path / "other.yaml").write_text("problem: tailchase\n")
    (tmp_path / "afile").write_text("I am a file")
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    if "-o" not in args and args[0] == "solve":
        args += ["-o", str(tmp_path / "out.h5")]
    return args


def _one_error_line(code, out, err, needle):
    assert code == 2, err
    assert "Traceback" not in err and "Traceback" not in out
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0], err


@pytest.mark.parametrize("case", BAD, ids=[c[0] for c in BAD])
def test_bad_input_exits_2_with_one_clear_line_and_writes_nothing(tmp_path, case, capsys):
    # in this process (``run_cli``, the entry point's own ``run``): the real process's exit code
    # and streams are checked once below
    _, args, needle = case
    args = _bad_args(tmp_path, args)
    before = sorted(p.name for p in tmp_path.iterdir())
    capsys.readouterr()
    code = run_cli(*args)
    out, err = capsys.readouterr()
    _one_error_line(code, out, err, needle)
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_bad_input_through_the_real_entry_point_exits_2_with_one_line(tmp_path):
    # ``python -m dubins_nav.cli.main``: its exit status and stderr, not only ``run``'s return
    _, args, needle = BAD[2]
    args = _bad_args(tmp_path, args)
    before = sorted(p.name for p in tmp_path.iterdir())
    res = cli(*args)
    _one_error_line(res.returncode, res.stdout, res.stderr, needle)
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


def _viridis_disc_shows(png, csv):
    """The time map's disc (the leftmost viridis region; the colour bar is the other) shows the
    CSV's values: each CSV point's pixel, placed by the disc's bounding box (x and y span
    -r_max..r_max), has the viridis colour of its value scaled to the data's range."""
    from conftest import colormap_index, png_pixels

    idx = colormap_index(png_pixels(png), "viridis")
    cols = np.isfinite(idx).any(axis=0)
    c0 = int(np.argmax(cols))
    c1 = c0 + int(np.argmin(cols[c0:])) - 1          # the disc ends where the gap before the bar starts
    rows_in = np.isfinite(idx[:, c0:c1 + 1]).any(axis=1)
    r0, r1 = int(np.argmax(rows_in)), len(rows_in) - 1 - int(np.argmax(rows_in[::-1]))
    assert c1 - c0 > 200 and abs((c1 - c0) - (r1 - r0)) < 5   # a round disc (equal aspect)
    table = np.loadtxt(csv, delimiter=",", skiprows=1)
    x, y, v = table[:, 2], table[:, 3], table[:, 4]
    rmax = table[:, 0].max()
    px = np.round((c0 + c1) / 2 + x / rmax * (c1 - c0) / 2).astype(int)
    py = np.round((r0 + r1) / 2 - y / rmax * (r1 - r0) / 2).astype(int)
    shown = idx[py, px]
    seen = np.isfinite(shown)              # not on a contour line, the edge or the marker
    assert seen.mean() > 0.7, seen.mean()
    diff = np.abs(shown - (v - v.min()) / (v.max() - v.min()))[seen]
    assert np.median(diff) < 0.02 and diff.max() < 0.1, (np.median(diff), diff.max())


def test_solve_writes_a_table_that_info_and_figures_read(tmp_path, capsys):
    # the solve through the real entry point (its exit status once on the good path); info and
    # the figure in this process
    out = tmp_path / "small.h5"
    res = cli("solve", "inspection", CFG, "-o", str(out), "--quiet", "--threads", "1", *_sets(*SMALL_INSPECTION))
    assert res.returncode == 0, res.stderr
    assert [p.name for p in tmp_path.iterdir()] == ["small.h5"]
    capsys.readouterr()
    assert run_cli("tables", "info", str(out)) == 0
    info = capsys.readouterr().out
    for text in ("inspection table", "value", "hazard", "converged", "min_nonzero_time", "grid.r.points", "24"):
        assert text in info, text
    png = tmp_path / "map.png"
    assert run_cli("figures", "time-map", str(out), "-o", str(png)) == 0, capsys.readouterr().err

    from dubins_nav.plots.maps import over_heading
    from dubins_nav.tables import Table

    t = Table(out)
    # the CSV beside the figure is the table's minimum over the own heading, and the figure shows it
    table = np.loadtxt(png.with_suffix(".csv"), delimiter=",", skiprows=1)
    r, psi, vmin = over_heading(t.grid, np.asarray(t.array("time"), dtype=float))
    assert table.shape == (r.size * psi.size, 5)
    assert np.allclose(table[:, 0], np.repeat(r, psi.size)) and np.allclose(table[:, 4], vmin.ravel())
    _viridis_disc_shows(png, png.with_suffix(".csv"))
    assert "points: 24" in t.attrs["config_yaml"]  # the effective config, overrides applied
    assert "grid.r.points=24" in t.attrs["overrides"]
