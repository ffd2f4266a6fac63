"""Simulation: kinematics, scenarios, the Monte Carlo executor and statistics.

A scenario is a module (``duel``, ``intercept``: their loops are compiled in ``kernels``) or a
package whose modules keep its concerns apart: ``schema`` (its config), ``world`` (the tables,
parameters and initial placement of a run), ``loop`` (the flight), ``record`` (a single run's
series and plots) and ``study`` (a study's statistics and plots). Either way its top level
describes the scenario and offers:

- ``CONFIG``: its frozen config dataclass (YAML key ``scenario: <name>``);
- ``OUTCOMES``: the outcome names its summary rows use;
- ``prepare(cfg)``: open and check every table it reads (TableError naming the file), in the
  main process before any run;
- ``run(cfg, seed_sequence, record) -> engine.RunResult``: one run, reproducible from the seed;
- ``run_one(cfg, index, seed_sequence) -> dict``: the summary row (picklable, for workers);
- ``plot_run(result, outdir) -> list[Path]`` and optionally ``plot_many(rows, outdir)``.
"""

from __future__ import annotations

import importlib

SCENARIOS = ("duel", "intercept", "inspection", "obstacles", "navigation", "urban")


def get(name: str):
    """The scenario module for ``name`` (imported on demand)."""
    if name not in SCENARIOS:
        raise KeyError(name)
    return importlib.import_module(f"{__name__}.{name}")


def registry() -> dict[str, type]:
    """Scenario name -> config dataclass, for ``config.load_as``."""
    return {name: get(name).CONFIG for name in SCENARIOS}
