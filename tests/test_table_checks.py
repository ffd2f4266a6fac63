"""A table is checked against its own stored config when opened (``tables.Table``): the attributes
the config fixes (``table_contents`` of each problem), the datasets its problem must hold and the
values they may hold. Each class of damage is made by copying a solved demo table and changing it
with h5py; the Python open raises TableError naming the file, and ``tables info`` exits 2 with one
``error:`` line naming it. Every table is tiny: the whole file runs in seconds."""

from __future__ import annotations

import contextlib
import io
import shutil
from pathlib import Path

import h5py
import numpy as np
import pytest

from conftest import ROOT, TINY, run_cli
from dubins_nav.tables import Table, TableError

# demo variants beside the tiny tables: the other model of waypoint and obstacle
VARIANTS = {"waypoint_wind": ("waypoint", ["model.model=wind"]), "obstacle_safe": ("obstacle", ["model.model=safe"])}


@pytest.fixture(scope="module")
def demo(tiny_tables, tracking_tables, tmp_path_factory):
    """{name: path} of a solved table of every demo config (configs/demo/*.yaml) and variant."""
    out = tmp_path_factory.mktemp("checks")
    paths = dict(tiny_tables)
    paths["tracking_shadow"], paths["tracking_orbit"] = tracking_tables
    for name, (problem, extra) in VARIANTS.items():
        paths[name] = out / f"{name}.h5"
        sets = [a for s in TINY[problem] + extra for a in ("--set", s)]
        assert run_cli("solve", problem, ROOT / f"configs/demo/{problem}.yaml", "-o", paths[name], "-q", *sets) == 0
    paths["navigation"] = out / "navigation.h5"
    assert run_cli("solve", "navigation", ROOT / "configs/demo/navigation.yaml", "-o", paths["navigation"], "-q") == 0
    return paths


def _copy(demo: dict, name: str, tmp_path: Path, change) -> Path:
    """A copy of demo table ``name`` changed by ``change(h5py.File)``."""
    path = tmp_path / f"{name}.h5"
    shutil.copy(demo[name], path)
    with h5py.File(path, "a") as f:
        change(f)
    return path


def _attr(group: str, name: str, value):
    def change(f):
        f[group].attrs[name] = value
    return change


def _cell(dataset: str, value: float):
    """Set one cell of ``dataset`` (in the middle of the grid) to ``value``."""
    def change(f):
        a = f[dataset][...]
        a[tuple(n // 2 for n in a.shape)] = value
        f[dataset][...] = a
    return change


def _info(path: Path) -> tuple[int, list[str]]:
    """``dubins-nav tables info PATH`` in this process: (exit code, its non-blank stderr lines)."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = run_cli("tables", "info", path)
    return code, [ln for ln in err.getvalue().splitlines() if ln.strip()]


def _refused(path: Path, *words: str, at_open: bool) -> str:
    """The table is refused with one TableError line naming the file and ``words``: by the open
    itself when ``at_open``, else by reading its datasets (``check_all``); ``tables info`` exits 2
    with that one ``error:`` line. Returns the message."""
    with pytest.raises(TableError) as exc:
        t = Table(path)
        assert not at_open, "opened"
        t.check_all()
    text = str(exc.value)
    assert text.startswith(f"{path}: ") and "\n" not in text, text
    for w in words:
        assert w in text, text
    code, lines = _info(path)
    assert code == 2 and lines == [f"error: {text}"], (code, lines)
    return text


def test_every_untampered_demo_table_opens_and_reads(demo):
    for name, path in demo.items():
        t = Table(path)
        t.check_all()
        code, lines = _info(path)
        assert code == 0 and lines == [], (name, code, lines)


# (demo table, group, attribute, tampered value, what the message names)
CONTRADICTIONS = [
    ("navigation", "/", "d", 0.5, "model.d = 0.1"),
    ("navigation", "/", "u_max", 30.0, "model.u_max = 1"),
    ("navigation", "/", "r_min", 0.3, "grid.r_w.lo = 0.05"),
    ("navigation", "/", "penalty", 1.0, "model.penalty = 10000"),
    ("navigation", "/", "v", 1.0, "model.v = 0.1"),
    ("navigation", "/", "sigma_o", 0.5, "model.sigma_o"),
    ("navigation", "/", "controls", np.array([-30.0, 0.0, 30.0]), "model.controls = [-1, 0, 1]"),
    ("tracking_shadow", "/", "d", 80.0, "model.d = 50"),
    ("tracking_shadow", "/", "D", 1.0, "model.D = 5"),
    ("tracking_shadow", "/", "u_max", 3.0, "model.u_max = 0.3"),
    ("tracking_shadow", "/", "beta", 0.5, "model.beta"),
    ("tracking_shadow", "/", "table", "orbit", "table = 'shadow'"),
    ("tracking_orbit", "/", "v", 20.0, "model.v = 10"),
    ("waypoint", "/", "rho_min", 1.0, "model.v / model.u_max = 0.2"),
    ("waypoint", "/", "model", "wind", "model.model = 'deterministic'"),
    ("obstacle", "/", "penalty", 5.0, "model.penalty"),
    ("obstacle", "/", "sigma", 1.0, "model.sigma_o"),
    ("obstacle", "/", "model", "safe", "model.model = 'hazard'"),
    ("inspection", "/", "controls", np.array([-1.0, 1.0]), "model.controls"),
    ("tailchase", "/", "penalty", 1.0, "model.penalty"),
    ("tailchase", "blue", "controls", np.array([-1.0, 0.0, 1.0]), "model.controls_blue"),
    ("tailchase", "red", "controls", np.array([-0.5, 0.5]), "model.controls_red"),
    ("tailchase", "blue", "avoidance", "none", "model.avoidance = 'iterate'"),
]


@pytest.mark.parametrize("name, group, attr, value, expected", CONTRADICTIONS,
                         ids=[f"{c[0]}-{c[1].strip('/') or 'root'}-{c[2]}" for c in CONTRADICTIONS])
def test_an_attribute_that_contradicts_the_stored_config_is_refused_on_open(demo, tmp_path, name, group, attr,
                                                                            value, expected):
    path = _copy(demo, name, tmp_path, _attr(group, attr, value))
    _refused(path, f"attribute {'' if group == '/' else group + ' '}{attr} = ", expected, at_open=True)


WRONG_KINDS = [
    ("navigation", "/", "d", "0.1", "expected a number"),
    ("navigation", "/", "u_max", np.array([1.0, 1.0]), "expected a number"),
    ("navigation", "/", "r_min", float("nan"), "expected a number"),
    ("tracking_shadow", "/", "penalty", b"1e4", "expected a number"),
    ("inspection", "/", "penalty", "10000", "expected a number"),
    ("waypoint", "/", "controls", "-0.5 0 0.5", "expected an array of numbers"),
    ("tailchase", "red", "controls", 0.5, "expected an array of numbers"),
    ("obstacle", "/", "model", 7, "expected a string"),
]


@pytest.mark.parametrize("name, group, attr, value, expected", WRONG_KINDS,
                         ids=[f"{c[0]}-{c[2]}-{type(c[3]).__name__}" for c in WRONG_KINDS])
def test_an_attribute_of_the_wrong_kind_is_refused_on_open(demo, tmp_path, name, group, attr, value, expected):
    path = _copy(demo, name, tmp_path, _attr(group, attr, value))
    _refused(path, f"attribute {'' if group == '/' else group + ' '}{attr} = ", expected, at_open=True)


def test_attributes_within_float_rounding_of_the_config_and_missing_ones_are_the_configs(demo, tmp_path):
    """Float tolerance: a copy a few units of rounding off is the config's value. A missing one
    reads as the config's (readers index them; the config is what they copy): the controller flies
    the config's radius and turn rate."""
    from dubins_nav.control.navigation import load_navigation_table

    def change(f):
        f.attrs["u_max"] = 1.0 + 1e-12
        del f.attrs["d"], f.attrs["r_min"]

    path = _copy(demo, "navigation", tmp_path, change)
    t = Table(path)
    assert (t.attrs["d"], t.attrs["r_min"]) == (t.config.model.d, t.config.grid.r_w.lo)
    table = load_navigation_table(path)
    assert (table.d, table.r_min, table.u_max) == pytest.approx((0.1, 0.05, 1.0), rel=1e-9)
    assert _info(path) == (0, [])


MISSING = [
    ("inspection", lambda f: f.__delitem__("hazard"), "/hazard"),
    ("inspection", lambda f: f.__delitem__("penalty"), "/penalty"),
    ("navigation", lambda f: f.__delitem__("control"), "/control"),
    ("tracking_shadow", lambda f: f.__delitem__("control"), "/control"),
    ("waypoint", lambda f: f.__delitem__("time"), "/time"),
    ("obstacle_safe", lambda f: f.__delitem__("target"), "/target"),
    ("tailchase", lambda f: f.__delitem__("red"), "red/value"),
    ("tailchase", lambda f: f["blue"].__delitem__("avoid"), "blue/avoid"),
]


@pytest.mark.parametrize("name, change, dataset", MISSING, ids=[f"{c[0]}-{c[2]}" for c in MISSING])
def test_a_missing_dataset_the_problem_must_hold_is_refused(demo, tmp_path, name, change, dataset):
    path = _copy(demo, name, tmp_path, change)
    _refused(path, f"no dataset {dataset}", "table holds", at_open=False)


def test_a_dataset_of_another_rank_counts_as_missing(demo, tmp_path):
    def change(f):
        del f["time"]
        f["time"] = np.zeros(3, dtype=np.float32)

    _refused(_copy(demo, "inspection", tmp_path, change), "no dataset /time over the grid", at_open=False)


def test_the_optional_group_may_be_missing(demo, tmp_path):
    """``blue_plain`` exists only where an avoidance pass added cells: a table without it is whole."""
    path = _copy(demo, "tailchase", tmp_path, lambda f: f.__delitem__("blue_plain") if "blue_plain" in f else None)
    Table(path).check_all()


# (demo table, dataset, tampered cell value, what the message names)
OUT_OF_RANGE = [
    ("navigation", "control", 30.0, "/control has 1 cells not among model.controls [-1, 0, 1], e.g. 30"),
    ("navigation", "control", 0.5, "not among model.controls"),  # within u_max, but not a control
    ("tracking_shadow", "control", 1.0, "not among model.controls [-0.3, 0, 0.3]"),
    ("waypoint", "control", -2.0, "not among the feedback (5.15) with model.u_max"),
    ("obstacle", "control", 0.25, "not among model.controls"),
    ("tailchase", "blue/control", 5.0, "blue/control has 1 cells not among model.controls_blue"),
    ("inspection", "time", -1.0, "/time has 1 cells outside [0, inf], e.g. -1"),
    ("navigation", "time", -0.5, "/time has 1 cells outside [0, inf]"),
    ("tailchase", "red/time", -np.inf, "red/time has 1 cells outside"),
    ("waypoint_wind", "value", -3.0, "/value has 1 cells outside"),
    ("tracking_orbit", "value", -1.0, "/value has 1 cells outside"),
    ("navigation", "hazard", 2e4, "/hazard has 1 cells outside [0, 10000] (model.penalty), e.g. 20000"),
    ("inspection", "hazard", 1.01e4, "/hazard has 1 cells outside [0, 10000]"),
    ("tailchase", "blue/hazard", -5.0, "blue/hazard has 1 cells outside [0, 10000]"),
    ("obstacle", "value", 1.1e4, "/value has 1 cells outside [0, 10000]"),  # the hazard model's V = H
    ("obstacle_safe", "probability", 1.5, "/probability has 1 cells outside [0, 1]"),
    ("inspection", "target", 2, "/target has 1 cells not among the mask values [0, 1], e.g. 2"),
]


@pytest.mark.parametrize("name, dataset, value, expected", OUT_OF_RANGE,
                         ids=[f"{c[0]}-{c[1]}-{c[2]:g}" for c in OUT_OF_RANGE])
def test_a_value_the_model_does_not_allow_is_refused_when_read(demo, tmp_path, name, dataset, value, expected):
    path = _copy(demo, name, tmp_path, _cell(dataset, value))
    _refused(path, expected, "solve it again", at_open=False)


def test_the_controllers_refuse_the_values_they_read(demo, tmp_path):
    """The readers go through the same open and ``array``: a control beyond u_max or a negative
    time never reaches a controller."""
    from dubins_nav.control.navigation import load_navigation_table
    from dubins_nav.control.roles import load_role_table
    from dubins_nav.control.tracking import load_tracking_table

    cases = [(lambda p: load_navigation_table(p, hazard=True), "navigation", "control", 30.0),
             (lambda p: load_tracking_table(p), "tracking_orbit", "control", -3.0),
             (lambda p: load_role_table(p, "/"), "inspection", "time", -1.0),
             (lambda p: load_role_table(p, "red"), "tailchase", "red/hazard", 3e4)]
    for load, name, dataset, value in cases:
        path = _copy(demo, name, tmp_path, _cell(dataset, value))
        with pytest.raises(TableError, match=f"^{path}: damaged table \\({dataset if '/' in dataset else '/' + dataset}"):
            load(path)
        path.unlink()


def test_rounding_of_the_stored_values_is_allowed(demo, tmp_path):
    """float32 rounding: a control one unit of float32 rounding off its turn rate, a hazard a few
    units above M and a time of -1e-9 are a table as solved (the value of that cell the hazard and
    its probability H / M, so that the identities hold to rounding)."""
    H = np.float32(1e4) * np.float32(1 + 1e-7)

    def change(f):
        for name, value in (("control", np.nextafter(np.float32(1.0), np.float32(2.0))),
                            ("hazard", H), ("value", H), ("probability", H / np.float32(1e4)),
                            ("time", np.float32(-1e-9))):
            _cell(name, value)(f)

    Table(_copy(demo, "navigation", tmp_path, change)).check_all()


# (demo table, dataset, a value out of line with the others at one cell, what the message names)
IDENTITIES = [
    ("navigation", "value", 123.0, "/hazard differs from max(value - time, 0) in 1 cells"),
    ("inspection", "time", 1e3, "/hazard differs from max(value - time, 0)"),
    ("tailchase", "red/hazard", 1.0, "red/hazard differs from max(value - time, 0)"),
    ("obstacle", "hazard", 0.5, "/hazard differs from value in 1 cells"),  # the hazard model's V = H
    ("obstacle_safe", "probability", 0.5, "/probability differs from hazard / penalty in 1 cells"),
]


@pytest.mark.parametrize("name, dataset, value, expected", IDENTITIES, ids=[f"{c[0]}-{c[1]}" for c in IDENTITIES])
def test_datasets_out_of_line_with_each_other_are_refused(demo, tmp_path, name, dataset, value, expected):
    """H = max(V - T, 0) (H = V without a running cost) and P = H / M, each dataset in its own range."""
    path = _copy(demo, name, tmp_path, _cell(dataset, value))
    _refused(path, expected, at_open=False)


@pytest.mark.parametrize("value", [-5.0, float("inf"), "0.3"])
def test_a_result_attribute_that_no_solve_writes_is_refused_on_open(demo, tmp_path, value):
    path = _copy(demo, "inspection", tmp_path, _attr("/", "min_nonzero_time", value))
    _refused(path, "attribute min_nonzero_time", "expected a finite number >= 0", at_open=True)


def test_a_table_solved_with_a_retired_solver_setting_still_opens(demo, tmp_path):
    """Tables written before solver.anderson, solver.correction and solver.method: multigrid were
    removed store them in their config: how a table was solved does not change what it holds, so
    it opens and reads; a config file that sets them is refused naming the key."""
    import yaml

    def retire(f):
        data = yaml.safe_load(f.attrs["config_yaml"])
        data["solver"].update(anderson=5, correction="global", method="multigrid")
        f.attrs["config_yaml"] = yaml.safe_dump(data)

    table = Table(_copy(demo, "navigation", tmp_path, retire))
    assert table.config.solver.method == "line"
    assert np.isfinite(table.array("value")).all()
    config = tmp_path / "old.yaml"
    demo_config = yaml.safe_load((ROOT / "configs/demo/navigation.yaml").read_text())
    config.write_text(yaml.safe_dump({**demo_config, "solver": {"anderson": 5}}))
    out = io.StringIO()
    with contextlib.redirect_stderr(out):
        code = run_cli("solve", "navigation", config, "-o", tmp_path / "x.h5", "-q")
    assert code == 2 and "solver.anderson" in out.getvalue() and "unknown key" in out.getvalue()
    assert not (tmp_path / "x.h5").exists()
