"""The problem and scenario registries: one list, modules checked on load, the CLI and the config
docs generated from them."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import types
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np
import pytest

from dubins_nav import config, docs
from dubins_nav.problems import PROBLEMS, Problem
from dubins_nav.registry import Registry, RegistryError
from dubins_nav.sim import SCENARIOS, Scenario, no_plots, no_stats

ROOT = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class FakeConfig:
    problem: Literal["fake"]


def _fake_module(name: str, **members) -> str:
    module = types.ModuleType(name)
    for k, v in members.items():
        setattr(module, k, v)
    sys.modules[name] = module
    return name


def _fake_registry(**members) -> Registry:
    reg = Registry("problem", Problem, "nowhere")
    reg.register("fake", "A fake problem.", module=_fake_module(f"fake_problem_{len(sys.modules)}", **members))
    return reg


def _noop(*args):
    return None


def test_every_registered_problem_and_scenario_passes_its_check():
    assert list(PROBLEMS) == ["inspection", "tailchase", "waypoint", "obstacle", "navigation", "tracking"]
    for name in PROBLEMS:
        p = PROBLEMS.get(name)
        assert p.name == name and p.module.__name__ == f"dubins_nav.problems.{name}"
        assert p.module.NAME == name  # the name tables and callers use
    assert PROBLEMS.get("tracking").estimate is not None and PROBLEMS.get("inspection").estimate is None
    assert list(SCENARIOS) == ["duel", "intercept", "inspection", "obstacles", "navigation", "urban"]
    for name in SCENARIOS:
        s = SCENARIOS.get(name)
        assert s.name == name and len(s.OUTCOMES) >= 1
    assert SCENARIOS.get("duel").extra_stats is no_stats  # the default of an optional member
    assert SCENARIOS.get("urban").plot_many is not no_plots


def test_a_problem_module_missing_a_member_is_refused_naming_it():
    reg = _fake_registry(NAME="fake", CONFIG=FakeConfig, grid=_noop, solve=_noop)
    with pytest.raises(RegistryError, match=r"problem 'fake' \(fake_problem_\d+\): missing memory_bytes; a problem "
                       r"module must provide NAME, CONFIG, grid, memory_bytes, solve, table_contents$"):
        reg.get("fake")


def test_a_member_of_the_wrong_kind_or_a_config_for_another_name_is_refused():
    with pytest.raises(RegistryError, match="solve is a int; expected a function"):
        _fake_registry(NAME="fake", CONFIG=FakeConfig, grid=_noop, memory_bytes=_noop, table_contents=_noop, solve=3).get("fake")

    @dataclass(frozen=True)
    class Other:
        problem: Literal["other"]

    with pytest.raises(RegistryError, match=r"CONFIG Other must have the field problem: Literal\['fake'\]"):
        _fake_registry(NAME="fake", CONFIG=Other, grid=_noop, memory_bytes=_noop, table_contents=_noop, solve=_noop).get("fake")
    with pytest.raises(RegistryError, match="NAME is 'other'; expected 'fake'"):
        _fake_registry(NAME="other", CONFIG=FakeConfig, grid=_noop, memory_bytes=_noop, table_contents=_noop, solve=_noop).get("fake")
    with pytest.raises(RegistryError, match="CONFIG is 3; expected its config dataclass"):
        _fake_registry(NAME="fake", CONFIG=3, grid=_noop, memory_bytes=_noop, table_contents=_noop, solve=_noop).get("fake")


def test_a_complete_module_loads_with_its_optional_member_defaulted():
    reg = _fake_registry(NAME="fake", CONFIG=FakeConfig, grid=_noop, memory_bytes=_noop, table_contents=_noop, solve=_noop)
    p = reg.get("fake")
    assert p.estimate is None and p.CONFIG is FakeConfig and p.help == "A fake problem."
    assert "fake" in reg.configs and reg.configs["fake"] is FakeConfig and list(reg.configs) == ["fake"]
    with pytest.raises(RegistryError, match="registered twice"):
        reg.register("fake", "again")


def test_a_scenario_module_missing_a_member_is_refused_naming_it():
    reg = Registry("scenario", Scenario, "nowhere")

    @dataclass(frozen=True)
    class Cfg:
        scenario: Literal["fake"]

    reg.register("fake", "x", module=_fake_module("fake_scenario_mod", CONFIG=Cfg, OUTCOMES=("done",),
                                                  prepare=_noop, run=_noop, plot_run=_noop))
    with pytest.raises(RegistryError, match=r"scenario 'fake' \(fake_scenario_mod\): missing run_one; a scenario "
                       "module must provide CONFIG, OUTCOMES, prepare, run, run_one, plot_run$"):
        reg.get("fake")


def test_the_solve_and_simulate_commands_are_the_registries():
    from dubins_nav.cli.main import solve_app
    from dubins_nav.cli.simulate import simulate_app

    assert [c.name for c in solve_app.registered_commands] == list(PROBLEMS)
    assert [c.name for c in simulate_app.registered_commands] == list(SCENARIOS)
    for c, e in zip(solve_app.registered_commands, PROBLEMS.entries()):
        assert c.callback.__doc__ == e.help


def test_help_imports_no_problem_or_scenario_module():
    code = ("import sys; from dubins_nav.cli.main import run; run(['solve', '--help']); "
            "print(sorted(m for m in sys.modules if m.startswith(('dubins_nav.problems.', 'dubins_nav.sim.', "
            "'numba', 'h5py'))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip().splitlines()[-1] == "[]"


def test_sets_are_named_boolean_masks_over_the_grid():
    """Every problem with sets returns a frozen record of boolean masks broadcastable to its grid."""
    for name in ("inspection", "tailchase", "waypoint", "obstacle", "navigation"):
        cfg, _ = config.load(ROOT / f"configs/demo/{name}.yaml", [], problem=name)
        p = PROBLEMS.get(name)
        g = p.grid(cfg)
        s = p.module.sets(cfg, g)
        assert dataclasses.is_dataclass(s) and not isinstance(s, tuple)
        for f in dataclasses.fields(s):
            mask = getattr(s, f.name)
            assert mask.dtype == bool and np.broadcast_shapes(mask.shape, g.shape) == g.shape
            assert mask.any(), (name, f.name)  # each demo set holds cells


def test_a_yaml_key_kept_for_a_renamed_field_reads_and_writes_the_old_key():
    cfg, effective = config.load(ROOT / "configs/demo/waypoint.yaml", ["model.model=wind"], problem="waypoint")
    assert cfg.model.dynamics == "wind" and "\n  model: wind\n" in effective
    cfg, _ = config.load(ROOT / "configs/demo/obstacle.yaml", ["model.model=safe"], problem="obstacle")
    assert cfg.model.objective == "safe"
    with pytest.raises(config.ConfigError, match="model.dynamics: unknown key; expected one of model, v, u_max"):
        config.load(ROOT / "configs/demo/waypoint.yaml", ["model.dynamics=wind"], problem="waypoint")


def test_configs_readme_tables_are_generated_from_the_schemas():
    assert docs.main(["--check"]) == 0, "configs/README.md is stale: run python -m dubins_nav.docs"
    text = docs.README.read_text()
    for name in list(PROBLEMS):  # every key of every problem, with its help text
        for key, _, _, meaning in docs.rows(PROBLEMS.get(name).CONFIG, skip=("problem",)):
            assert f"| `{key}` |" in text and docs._cell(meaning) in text
    start = docs.BEGIN.format("problem tracking")
    with pytest.raises(ValueError, match="no generated table for problem tracking"):
        docs.render(text.replace(start, ""))
