"""The ``simulate urban`` config (chapter 10): the two tables, the buildings, the UAV's start, the
target's motion, who flies, and the single runs' panels."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from ...config import Invalid, spec
from ...geometry.buildings import BuildingConfig, check_buildings
from ..config import PoseConfig, TimingConfig, check_range

CONTROLLERS = ("orbit", "avoid")


@dataclass(frozen=True)
class PathTargetConfig:
    """The target: a street path (list of [x, y] m, driven at ``speed``) or, without a path, a
    random walk from ``start``; ``sigma`` the Brownian intensity (10.4)-(10.5) added either way."""

    path: tuple[tuple[float, ...], ...] | None = spec(None, help="street path: [[x, y], ...] (m)")
    speed: float = spec(4.5, gt=0, help="speed along the path (m/s)")
    start: tuple[float, ...] = spec((0.0, 0.0), help="[x, y] without a path (m)")
    sigma: float = spec(0.0, ge=0, help="Brownian intensity (m/sqrt(s)); 0 and no path: stationary")

    def validate(self) -> None:
        if len(self.start) != 2:
            raise Invalid("start", f"got {list(self.start)}; expected [x, y]")
        if self.path is not None:
            if len(self.path) < 2 or any(len(p) != 2 for p in self.path):
                raise Invalid("path", "expected at least two [x, y] points")
            if min(math.dist(a, b) for a, b in zip(self.path, self.path[1:])) == 0:
                raise Invalid("path", "expected no repeated consecutive points")


@dataclass(frozen=True)
class RandomStartConfig:
    """A UAV start drawn per run: distance r (m) from the target's start, uniform bearing and heading."""

    r: tuple[float, ...] = spec((10.0, 90.0), help="[lo, hi] distance from the target (m)")

    def validate(self) -> None:
        check_range("r", self.r, lo=0.0)


@dataclass(frozen=True)
class UavConfig:
    """The UAV's start: a fixed pose, or ``random`` per run (the study)."""

    start: PoseConfig | None = spec(None, help="fixed start pose (m, radians)")
    random: RandomStartConfig | None = spec(None, help="random start per run")

    def validate(self) -> None:
        if (self.start is None) == (self.random is None):
            raise Invalid("start", "expected exactly one of start or random")


@dataclass(frozen=True)
class UrbanConfig:
    """``dubins-nav simulate urban``: one target, buildings, UAVs on the chapter 10 controllers."""

    scenario: Literal["urban"]
    avoid_table: str = spec(help="the 4-D tracking table (solve tracking, table: shadow)")
    orbit_table: str = spec(help="the (r_T, phi_T) tracking table (solve tracking, table: orbit)")
    buildings: tuple[BuildingConfig, ...] = spec(help="the environment's buildings")
    uav: UavConfig = spec(help="the UAV's start")
    altitude: float = spec(80.0, gt=0, help="the UAV's altitude h (m)")
    h_min: float = spec(10.0, gt=0, help="building points below this height are not used (m)")
    reach: float = spec(200.0, gt=0, help="shadow obstacles farther than this from the target are dropped "
                        "(m); at least a UAV's distance plus the table's r_o range")
    spacing: float | None = spec(None, gt=0, help="obstacle spacing along the shadow edges (m); "
                                 "default one diameter, 2 D of the table")
    use: tuple[int, ...] | None = spec(None, help="indices of the buildings used (default all)")
    count: tuple[int, ...] | None = spec(None, help="study: N_B per run, cycled; random subsets")
    target: PathTargetConfig = spec(PathTargetConfig(), help="the target's motion")
    controllers: tuple[Literal["orbit", "avoid"], ...] = spec(("orbit", "avoid"), help="who flies")
    lookup: Literal["nearest", "linear"] = spec("nearest", help="table lookup")
    timing: TimingConfig = spec(TimingConfig(sample_time=0.1, max_time=600.0))
    snapshots: tuple[float, ...] | None = spec(None, help="single runs: times (s) of the snapshot "
                                               "panels (default four, evenly spread)")
    shadow_times: tuple[float, ...] = spec((0.0, 60.0), help="single runs: target times (s) of the "
                                           "shadow panels (Fig. 10.4)")

    def validate(self) -> None:
        check_buildings("buildings", self.buildings, self.altitude, self.h_min)
        n = len(self.buildings)
        if self.use is not None and (len(set(self.use)) != len(self.use) or not all(0 <= i < n for i in self.use)):
            raise Invalid("use", f"expected distinct indices 0 .. {n - 1}")
        pool = len(self.use) if self.use is not None else n
        if self.count is not None and not all(1 <= c <= pool for c in self.count):
            raise Invalid("count", f"expected building counts between 1 and {pool}")
        if len(set(self.controllers)) != len(self.controllers):
            raise Invalid("controllers", "expected distinct controllers")

    def tables(self) -> list[str]:
        return [self.avoid_table, self.orbit_table]
