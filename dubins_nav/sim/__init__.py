"""Simulation: kinematics, scenarios, the Monte Carlo executor and statistics.

Each scenario (``duel``, ``intercept``, ...) is listed once in ``SCENARIOS`` below (with the
help text of ``dubins-nav simulate NAME``). It is a module (``duel``, ``intercept``: their loops are
compiled in ``kernels``) or a package whose modules keep its concerns apart: ``schema`` (its
config), ``world`` (the tables, parameters and initial placement of a run), ``loop`` (the flight),
``record`` (a single run's series and plots) and ``study`` (a study's statistics and plots); a
package's compiled step loop is its ``compiled`` (inspection, navigation) and the Python loop the
tests hold it to its ``reference`` (inspection; navigation's Python loop flies its recorded runs).
Obstacles and urban still fly Python loops. Either
way its top level provides what ``Scenario`` lists, checked when the registry first imports it:

- ``CONFIG``: its frozen config dataclass, with ``scenario: Literal["<name>"]``;
- ``OUTCOMES``: the outcome names its summary rows use;
- ``prepare(cfg)``: open and check every table it reads (TableError naming the file), in the
  main process before any run;
- ``run(cfg, seed_sequence, record) -> engine.RunResult``: one run, reproducible from the seed (its
  world from the seed, its compiled step loop, its summary);
- ``run_one``: ``montecarlo.run_one`` itself, re-exported (the one Monte Carlo entry point, which
  calls the scenario's ``run`` through this registry);
- ``plot_run(result, outdir) -> list[Path]``; optionally ``plot_many(rows, outdir) -> list[Path]``
  and ``extra_stats(rows) -> list[dict]`` (aggregate rows beyond the outcome rates);
- ``SCENE``: the plots module (``dubins_nav.plots.<SCENE>``) whose ``scene(series_csv, meta)``
  draws its animation frames (``plots.animate``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from types import ModuleType

from ..registry import Registry


def no_plots(rows: list[dict], outdir) -> list:
    """A study with no figures of its own."""
    return []


def no_stats(rows: list[dict]) -> list[dict]:
    """A study with no aggregate rows beyond the outcome rates."""
    return []


@dataclass(frozen=True)
class Scenario:
    """A registered scenario module's members, checked (see the module docstring)."""

    name: str
    help: str
    module: ModuleType
    CONFIG: type
    OUTCOMES: tuple
    prepare: Callable
    run: Callable
    run_one: Callable
    plot_run: Callable
    plot_many: Callable = no_plots
    extra_stats: Callable = no_stats
    SCENE: str | None = None


SCENARIOS: Registry[Scenario] = Registry("scenario", Scenario, __name__)
SCENARIOS.register("duel", """Section 4.6 duel (Figs. 4.6-4.7): blue and red each on its own tail-chase table, blue with or
    without avoiding unsafe configurations. Outcomes: blue_tail, red_tail, collision, timeout.""")
SCENARIOS.register("intercept", """Section 7.5 intercept (Figs. 7.6-7.8): blue among N stochastic reds on the one-step look-ahead
    (7.48)-(7.49). Outcomes: intercept, collision, timeout.""")
SCENARIOS.register("inspection", """Chapters 6 and 9 (Figs. 9.7-9.11): N blues inspecting M stochastic reds on the min-max
    assignment (9.20), sequential and dynamic (switching rule (9.27)) on the same red trajectories.
    Outcomes: complete, timeout.""")
SCENARIOS.register("obstacles", """Chapters 5 and 8 (Figs. 5.5, 5.6, 8.4, 8.5): a UAV to a waypoint among N Brownian obstacles on
    the composed look-ahead (5.38) or (8.38)-(8.41), or flying straight; optional no-control
    reference on the same world. Outcomes: reached, collided, timeout.""")
SCENARIOS.register("navigation", """Chapter 11 (Figs. 11.3-11.8): a UAV to a waypoint among N obstacles on the 4-D navigation table:
    multi-step search BFS / DFS / BFSC (11.57)-(11.63), one-step look-ahead or max-hazard (11.56);
    failed searches ('ask for help') are counted. Outcomes: reached, collided, timeout.""")
SCENARIOS.register("urban", """Chapter 10 (Figs. 10.4-10.7): a UAV orbits a ground target among buildings, on the orbit table
    (ignores shadows) and the shadow-avoiding control (10.27), from the same start. With `count` and
    --runs: the percent of time in shadow per number of buildings (Fig. 10.7). Outcome: done.""")


def scenario(name: str) -> Scenario:
    """The checked record of scenario ``name`` (imported on demand)."""
    return SCENARIOS.get(name)


def get(name: str) -> ModuleType:
    """The module of scenario ``name``, checked."""
    return SCENARIOS.get(name).module


def registry():
    """Scenario name -> config dataclass, for ``config.load_as`` (imports only the one looked up)."""
    return SCENARIOS.configs
