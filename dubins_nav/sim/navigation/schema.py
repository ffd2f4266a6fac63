"""The ``simulate navigation`` config (chapter 11): the table, the controller and its search, the
UAV, the waypoint, the obstacles fixed or at random, the controllers compared."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from ...config import Invalid, spec
from ..schema import AreaConfig, PointConfig, PoseConfig, TimingConfig, check_object_steps

# every decision evaluates every obstacle at every search node: 10,000 obstacles make a 600-step
# run about 10 s on one core (the paper's largest study: 50)
MAX_OBSTACLES = 10_000
# nodes of one decision's search tree (11.63), sum of A^k for k = 1 .. n_max: the paper's
# largest, 5 actions at n_max 5, has 3,905; 5 actions at the largest n_max 8, 488,280
MAX_SEARCH_NODES = 1_000_000


def search_nodes(actions: int, n_max: int) -> int:
    """Nodes of the full search tree of ``actions`` turn rates to depth ``n_max`` (11.63)."""
    return sum(actions ** k for k in range(1, n_max + 1))


def check_search(key: str, actions: int, n_max: int) -> None:
    """Invalid naming ``key`` when the search tree exceeds MAX_SEARCH_NODES."""
    nodes = search_nodes(actions, n_max)
    if nodes > MAX_SEARCH_NODES:
        raise Invalid(key, f"got {actions} actions at n_max {n_max}, a search tree of {nodes:.3g} nodes a decision; "
                      f"expected at most {MAX_SEARCH_NODES:,}: fewer actions or a smaller n_max")

Controller = Literal["bfs", "dfs", "bfsc", "lookahead", "max_hazard"]


@dataclass(frozen=True)
class SearchConfig:
    """The controller and its search (11.57)-(11.63)."""

    controller: Controller = spec("bfsc", help="bfs, dfs, bfsc (Appendix E), lookahead (one step) or "
                                  "max_hazard (11.56)")
    n_max: int = spec(3, ge=1, le=8, help="largest search depth (steps of timing.sample_time)")
    actions: tuple[float, ...] | None = spec(None, help="turn rates searched (default the table's controls)")
    lookup: Literal["linear", "nearest"] = spec("linear", help="table lookup: multilinear or nearest cell")
    on_failure: Literal["max_hazard", "planner"] = spec(
        "max_hazard", help="when no sequence within n_max lowers V_upper: max_hazard flies (11.56) for that step; "
        "planner asks for help: the UAV flies to the first corner of the shortest path around all the obstacles "
        "until the straight line to the waypoint is clear (control.planner)")
    clearance: float | None = spec(None, gt=0, help="planner: distance its path keeps from every obstacle's centre (m, more "
                                   "than the table's d); default d plus one turn radius v / u_max")

    def validate(self) -> None:
        if self.actions is not None:
            check_search("actions", len(self.actions), self.n_max)


@dataclass(frozen=True)
class RandomObstaclesConfig:
    """Random obstacles per run: uniform in ``area``, redrawn while within ``clearance`` of the
    UAV's start or of the waypoint."""

    count: int = spec(0, ge=0, le=MAX_OBSTACLES, help="number of obstacles N (at most 10,000: each decision "
                      "evaluates every obstacle at every search node)")
    counts: tuple[int, ...] | None = spec(None, ge=0, le=MAX_OBSTACLES, help="study: run k places "
                                          "counts[k % len(counts)] obstacles")
    area: AreaConfig = spec(AreaConfig(), help="where the obstacles start")
    clearance: float = spec(0.3, ge=0, help="no obstacle starts within this of the UAV or the waypoint (m)")


@dataclass(frozen=True)
class NavigationScenarioConfig:
    """``dubins-nav simulate navigation``: one UAV, one waypoint, N obstacles on a navigation table."""

    scenario: Literal["navigation"]
    table: str = spec(help="navigation table (dubins-nav solve navigation)")
    search: SearchConfig = spec(SearchConfig())
    compare: tuple[Controller, ...] | None = spec(None, help="study: also fly these controllers on the same "
                                                  "world and obstacle motion (common random numbers)")
    vehicle: PoseConfig = spec(PoseConfig(), help="the UAV's start pose")
    waypoint: PointConfig = spec(PointConfig(1.0, 0.0), help="the waypoint (fixed)")
    obstacles: tuple[PointConfig, ...] | None = spec(None, help="fixed obstacle starts (or random)")
    random: RandomObstaclesConfig | None = spec(None, help="random obstacle starts per run")
    obstacle_sigma: float | None = spec(None, ge=0, help="obstacles' Brownian intensity (sqrt(m/s)); "
                                        "default the table's sigma_o; 0: stationary")
    timing: TimingConfig = spec(TimingConfig(sample_time=0.1, max_time=120.0))
    substeps: int = spec(4, ge=1, le=64, help="arc points per step for the swept event check while turning")

    def validate(self) -> None:
        if (self.obstacles is None) == (self.random is None):
            raise Invalid("obstacles", "expected exactly one of obstacles (fixed starts) or random")
        key, n = self.largest_count()
        if n > MAX_OBSTACLES:
            raise Invalid(key, f"got {n:,} obstacles; expected at most {MAX_OBSTACLES:,} (each decision "
                          "evaluates every obstacle at every search node)")
        # a run draws every obstacle's increments for the whole horizon before any flight
        check_object_steps(key, self.timing, n, "obstacles")

    def largest_count(self) -> tuple[str, int]:
        """(key, number) of the most obstacles a run places: the fixed ones, or random.count(s)."""
        if self.random is None:
            return "obstacles", len(self.obstacles)
        if self.random.counts:
            return "random.counts", max(self.random.counts)
        return "random.count", self.random.count

    def controllers(self) -> tuple[str, ...]:
        """The primary controller, then the compared ones (no repeats)."""
        out = [self.search.controller]
        for c in self.compare or ():
            if c not in out:
                out.append(c)
        return tuple(out)
