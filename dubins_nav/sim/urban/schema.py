"""The ``simulate urban`` config (chapter 10): the two tables, the buildings, the UAV's start, the
target's motion, who flies, and the single runs' panels."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from ...config import Invalid, spec
from ...geometry.buildings import BuildingConfig, check_buildings
from ..schema import PoseConfig, TimingConfig, check_range
from ..engine import check_series_rows

CONTROLLERS = ("orbit", "avoid")

# every sample time computes the shadow of every building of the run (under 1 us each on one core
# in the compiled loop, about 0.15 ms in the Python reference.fly): at most 500 buildings and
# 400,000 building-steps a run (the paper's largest, Fig. 10.7 at max_time: 6,000 steps x 11
# buildings = 66,000)
MAX_BUILDINGS = 500
MAX_BUILDING_STEPS = 400_000
# shadow obstacles at one sample time: the avoiding control looks the table up for each within
# its r_o range, and the Python reference's overlap test holds obstacles x shadows x 8 edges
# numbers (10,000 x 500 x 8 x 8 B = 320 MB); the paper's: at most 11 x 135 = 1,485 (reach 200 m,
# spacing 10 m)
MAX_SHADOW_OBSTACLES = 10_000


def shadow_obstacle_bound(buildings: int, radius: float, spacing: float) -> int:
    """The most shadow obstacles at one sample time of ``buildings`` shadows kept within
    ``radius`` (m) of the target at ``spacing`` (m): a convex shadow's boundary inside a disc is
    at most the disc's perimeter 2 pi radius, plus one point for each of its at most 8 edges."""
    return buildings * (math.ceil(2.0 * math.pi * radius / spacing) + 8)


def check_shadow_obstacles(count: int, spacing: float, why: str) -> str | None:
    """The reason ``count`` shadow obstacles (at ``spacing`` m, ``why``: how it was estimated)
    are too many for one sample time, or None when they fit MAX_SHADOW_OBSTACLES."""
    if count <= MAX_SHADOW_OBSTACLES:
        return None
    return (f"got {spacing:g} m, up to {count:.3g} shadow obstacles at a sample time ({why}); expected at most "
            f"{MAX_SHADOW_OBSTACLES:,}: a larger spacing, a smaller reach or fewer buildings")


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
    use: tuple[int, ...] | None = spec(None, ge=0, help="indices of the buildings used (default all)")
    count: tuple[int, ...] | None = spec(None, ge=1, help="study: N_B per run, cycled; random subsets")
    target: PathTargetConfig = spec(PathTargetConfig(), help="the target's motion")
    controllers: tuple[Literal["orbit", "avoid"], ...] = spec(("orbit", "avoid"), help="who flies")
    lookup: Literal["nearest", "linear"] = spec("nearest", help="table lookup")
    timing: TimingConfig = spec(TimingConfig(sample_time=0.1, max_time=600.0))
    snapshots: tuple[float, ...] | None = spec(None, ge=0, help="single runs: times (s) of the snapshot "
                                               "panels (default four, evenly spread)")
    shadow_times: tuple[float, ...] = spec((0.0, 60.0), ge=0, help="single runs: target times (s) of the "
                                           "shadow panels (Fig. 10.4)")

    def validate(self) -> None:
        n = len(self.buildings)
        if n > MAX_BUILDINGS:
            raise Invalid("buildings", f"got {n:,} buildings; expected at most {MAX_BUILDINGS} (every sample "
                          "time computes each one's shadow)")
        check_buildings("buildings", self.buildings, self.altitude, self.h_min)
        if self.use is not None and (len(set(self.use)) != len(self.use) or not all(0 <= i < n for i in self.use)):
            raise Invalid("use", f"expected distinct indices 0 .. {n - 1}")
        pool = len(self.use) if self.use is not None else n
        if self.count is not None and not all(1 <= c <= pool for c in self.count):
            raise Invalid("count", f"expected building counts between 1 and {pool}")
        if len(set(self.controllers)) != len(self.controllers):
            raise Invalid("controllers", "expected distinct controllers")
        key, n_b = self.most_buildings()
        if self.steps() * n_b > MAX_BUILDING_STEPS:
            raise Invalid(key, f"got {n_b} buildings over {self.steps():,} sample times (the run's duration / "
                          f"timing.sample_time), {self.steps() * n_b:.3g} building-steps; expected at most "
                          f"{MAX_BUILDING_STEPS:,} (each a shadow to compute): fewer "
                          "buildings or a shorter timing.max_time")
        if self.spacing is not None:  # else the table's 2 D, checked when it is open (world.setup)
            why = check_shadow_obstacles(shadow_obstacle_bound(n_b, self.reach, self.spacing), self.spacing,
                                         f"{n_b} buildings within reach = {self.reach:g} m")
            if why:
                raise Invalid("spacing", why)

    def most_buildings(self) -> tuple[str, int]:
        """(key, number) of the most buildings a run uses: max(count), or all of use or buildings."""
        if self.count is not None:
            return "count", max(self.count)
        return ("use", len(self.use)) if self.use is not None else ("buildings", len(self.buildings))

    def duration(self) -> float:
        """How long a run lasts (s): to the path's end (or max_time without a path), at most max_time."""
        tg = self.target
        if tg.path is None:
            return self.timing.max_time
        length = sum(math.dist(a, b) for a, b in zip(tg.path, tg.path[1:]))
        return min(self.timing.max_time, length / tg.speed)

    def steps(self) -> int:
        """The sample times a run flies (at least one)."""
        return max(1, int(round(self.duration() / self.timing.sample_time)))

    def check_recorded(self) -> None:
        """ScenarioError when a recorded run's series (the target and each UAV) would be too long."""
        check_series_rows(self.steps(), 1 + len(self.controllers), "the target and each UAV")

    def tables(self) -> list[str]:
        return [self.avoid_table, self.orbit_table]
