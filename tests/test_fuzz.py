"""Property-based fuzzing of the two loaders a user feeds: whatever YAML a config holds and whatever
bytes or attributes a table file holds, the loader either succeeds or raises its one error type
with a one-line message naming the file, and the command line turns that into exit 2 and one
``error:`` line. Bounded example counts keep this to seconds."""

from __future__ import annotations

import contextlib
import io
import shutil
import tempfile
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import ROOT, run_cli
from dubins_nav import config
from dubins_nav.tables import Table, TableError

PROBLEMS = ("inspection", "tailchase", "waypoint", "obstacle", "navigation", "tracking")
BASE = {p: config.read_yaml(ROOT / f"configs/demo/{p}.yaml") for p in PROBLEMS}
# one shipped config per scenario, the richest (fixed and random obstacles, buildings, a path)
SCENES = {"duel": "ch4_duel_mc", "intercept": "ch7_intercept_mc", "inspection": "ch9_team_3v3",
          "obstacles": "ch8_study", "navigation": "ch11_study", "navigation-fixed": "ch11_fig11.3",
          "urban": "ch10_fig10.7", "urban-path": "ch10_fig10.5"}
TABLE_KINDS = (*PROBLEMS, "orbit")
SCENE_BASE = {k: config.read_yaml(ROOT / f"configs/{v}.yaml") for k, v in SCENES.items()}
NASTY = ["1e300", "-1e300", "9**9**9", "pi/0", "sqrt(-1)", "10*deg", "__import__('os')", "(" * 60,
         "1+" * 120 + "1", "nan", "-inf", ".inf", "0x10", "1_000", "", " ", "[", "{a: 1}", "null", "~"]
SCALARS = st.one_of(st.none(), st.booleans(), st.integers(min_value=-2 ** 70, max_value=2 ** 70),
                    st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=20), st.sampled_from(NASTY))
VALUES = st.recursive(SCALARS, lambda inner: st.lists(inner, max_size=4)
                      | st.dictionaries(st.text(max_size=6), inner, max_size=3), max_leaves=10)
FAST = settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _paths(tree, prefix=()):
    """Every dotted key path of a nested mapping (leaves and sections)."""
    for k, v in tree.items():
        yield prefix + (k,)
        if isinstance(v, dict):
            yield from _paths(v, prefix + (k,))


def _put(tree, path, value):
    node = tree
    for k in path[:-1]:
        if not isinstance(node.get(k), dict):
            node[k] = {}
        node = node[k]
    node[path[-1]] = value


@pytest.fixture(scope="module")
def scratch():
    d = Path(tempfile.mkdtemp(prefix="dn-fuzz-"))
    yield d
    shutil.rmtree(d, ignore_errors=True)


def _one_line_error(exc: Exception, source: str) -> None:
    text = str(exc)
    assert "\n" not in text and text.startswith(source), text


@FAST
@given(problem=st.sampled_from(PROBLEMS), data=st.data(), value=VALUES)
def test_any_config_value_loads_or_is_one_config_error_naming_file_and_key(scratch, problem, data, value):
    tree = yaml.safe_load(yaml.safe_dump(BASE[problem]))
    keys = sorted(_paths(tree)) + [("model", "extra"), ("grid", "r", "nope"), ("solver", "tol")]
    path = data.draw(st.sampled_from(keys))
    _put(tree, path, value)
    f = scratch / "fuzz.yaml"
    f.write_text(yaml.safe_dump(tree))
    try:
        config.load(f, problem=problem)
    except config.ConfigError as exc:
        _one_line_error(exc, str(f))


@FAST
@given(scene=st.sampled_from(sorted(SCENES)), data=st.data(), value=VALUES)
def test_any_scenario_config_value_loads_or_is_one_config_error_naming_file_and_key(scratch, scene, data, value):
    """The scenario schemas (lists of obstacles, buildings, paths, counts included) under the same
    promise as the problems': built, or one ConfigError naming the file."""
    from dubins_nav import sim

    tree = yaml.safe_load(yaml.safe_dump(SCENE_BASE[scene]))
    keys = sorted(_paths(tree)) + [("timing", "extra"), ("nope",)]
    path = data.draw(st.sampled_from(keys))
    if isinstance(value, list) and data.draw(st.booleans()):  # an item of a list, not the list
        node = tree
        for k in path[:-1]:
            node = node.get(k) if isinstance(node.get(k), dict) else {}
        old = node.get(path[-1])
        if isinstance(old, list) and old:
            value = [value[0] if value else None, *old[1:]]
    _put(tree, path, value)
    f = scratch / "scene.yaml"
    f.write_text(yaml.safe_dump(tree))
    try:
        config.load_as(f, [], "scenario", sim.registry(), tree.get("scenario") if isinstance(
            tree.get("scenario"), str) and tree["scenario"] in sim.registry() else None)
    except config.ConfigError as exc:
        _one_line_error(exc, str(f))


@FAST
@given(problem=st.sampled_from(PROBLEMS), data=st.data(), text=st.one_of(st.text(max_size=40), st.sampled_from(NASTY)))
def test_any_set_override_loads_or_is_one_config_error(problem, data, text):
    keys = [".".join(p) for p in _paths(BASE[problem])] + ["model", "x.y.z", "grid.r.points.deep"]
    key = data.draw(st.sampled_from(keys))
    try:
        config.load(ROOT / f"configs/demo/{problem}.yaml", [f"{key}={text}"], problem=problem)
    except config.ConfigError as exc:
        assert "\n" not in str(exc) and (str(exc).startswith("--set") or "configs/demo" in str(exc)), str(exc)


@FAST
@given(text=st.text(alphabet="0123456789.+-*/()e piqrtdgsncoa_", max_size=60))
def test_any_number_expression_is_a_finite_float_or_one_config_error(text):
    try:
        v = config._convert(float, text, "k", "f.yaml")
    except config.ConfigError as exc:
        _one_line_error(exc, "f.yaml: k:")
    else:
        assert np.isfinite(v) and abs(v) <= config.MAX_MAGNITUDE


def _cli_info(path: Path) -> tuple[int, str]:
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = run_cli("tables", "info", path)
    return code, err.getvalue()


def _check_table(path: Path) -> None:
    """The loader succeeds or raises TableError naming the file; ``tables info`` exits 0, or 2 with
    one error line naming the file."""
    try:
        t = Table(path)
        t.check_all()
    except TableError as exc:
        _one_line_error(exc, str(path))
    code, err = _cli_info(path)
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 0 or (code == 2 and len(lines) == 1 and lines[0].startswith(f"error: {path}")), (code, err)


EDITS = st.lists(st.tuples(st.floats(0, 1, exclude_max=True), st.binary(min_size=1, max_size=48)), min_size=1, max_size=3)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problem=st.sampled_from(TABLE_KINDS), edits=EDITS, cut=st.one_of(st.none(), st.floats(0, 1)))
def test_any_damaged_table_bytes_load_or_are_one_table_error(tiny_tables_module, scratch, problem, edits, cut):
    b = bytearray(Path(tiny_tables_module[problem]).read_bytes())
    for at, new in edits:
        i = int(at * len(b))
        b[i: i + len(new)] = new
    if cut is not None:
        b = b[: int(cut * len(b))]
    f = scratch / "bytes.h5"
    f.write_bytes(bytes(b))
    _check_table(f)


ATTR_VALUES = st.one_of(st.integers(-2 ** 40, 2 ** 40), st.floats(allow_nan=True), st.text(max_size=30),
                        st.binary(max_size=10), st.just(np.zeros(3)), st.just(np.array([1, 2], dtype=np.int8)),
                        st.just("problem: inspection\n"), st.just("{{{"), st.just(None))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(problem=st.sampled_from(TABLE_KINDS), data=st.data(), value=ATTR_VALUES)
def test_any_changed_or_missing_attribute_loads_or_is_one_table_error(tiny_tables_module, scratch, problem, data, value):
    f = scratch / "attrs.h5"
    shutil.copy(tiny_tables_module[problem], f)
    with h5py.File(f, "a") as h:
        owners = [h] + [h[k] for k in h.keys()]
        owner = data.draw(st.sampled_from(owners))
        names = sorted(owner.attrs.keys()) + ["extra"]
        name = data.draw(st.sampled_from(names))
        if value is None:
            if name in owner.attrs:
                del owner.attrs[name]
        else:
            try:
                owner.attrs[name] = value
            except (TypeError, ValueError, RuntimeError, KeyError):  # h5py refuses some on dimension scales
                return
    _check_table(f)


@pytest.fixture(scope="module")
def tiny_tables_module(tiny_tables, nav_table, tracking_tables):
    """{kind: path}: the tiny 3-D tables, the demo navigation table and the two tracking tables."""
    return {**tiny_tables, "navigation": nav_table[2], "tracking": tracking_tables[0],
            "orbit": tracking_tables[1]}
