"""The ``simulate obstacles`` config (chapters 5 and 8): the UAV, the waypoint, the obstacles fixed
or placed at random, the no-control reference, timing."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from ...config import Invalid, spec
from ..schema import AreaConfig, PointConfig, PoseConfig, TimingConfig


@dataclass(frozen=True)
class TargetConfig:
    """The waypoint: its start (ignored when ``random.waypoint``) and Brownian intensity."""

    x: float = spec(1.0, help="x position")
    y: float = spec(0.0, help="y position")
    sigma: float = spec(0.0, ge=0, help="Brownian intensity of the waypoint (sqrt(m/s)); 0: fixed")


@dataclass(frozen=True)
class RandomConfig:
    """Random placement per run (section 8.7): ``count`` obstacle centres uniform in ``area``,
    redrawn while one overlaps the UAV's start (``clear_start``: the UAV not in any A^i (8.11));
    the waypoint (``waypoint``) uniform in the area, redrawn while within R_min of the UAV (not in
    T (8.10))."""

    count: int = spec(ge=0, le=100_000, help="number of obstacles N (at most 100,000; the study's largest is 400)")
    area: AreaConfig = spec(AreaConfig(), help="the area (the UAV's start at its centre in section 8.7)")
    clear_start: bool = spec(True, help="no obstacle overlaps the UAV at the start")
    waypoint: bool = spec(True, help="draw the waypoint uniformly in the area too")
    walls: bool = spec(True, help="obstacles and the waypoint reflect at the area's walls")


@dataclass(frozen=True)
class ReferenceConfig:
    """The no-control reference flown on the same world (straight, u = 0)."""

    enabled: bool = spec(False, help="also fly the reference in every run")
    horizon: Literal["direct", "matched", "max_time"] = spec(
        "direct", help="direct: r_w(0) / v; matched: the controlled run's duration; max_time")


@dataclass(frozen=True)
class ObstaclesConfig:
    """``dubins-nav simulate obstacles``: one UAV, one waypoint, N Brownian obstacles."""

    scenario: Literal["obstacles"]
    waypoint_table: str = spec(help="waypoint table: (5.15) deterministic or (8.18) wind")
    obstacle_table: str = spec(help="obstacle table: hazard (5.24) or safe (8.31)")
    controller: Literal["composed", "waypoint", "none"] = spec(
        "composed", help="composed look-ahead, the waypoint table alone, or straight flight")
    form: Literal["consistent", "text"] = spec("consistent", help="composite cost: sum of generators "
                                               "(consistent) or of each table's own chain step (text)")
    obstacle_value: Literal["value", "hazard"] = spec(
        "value", help="per obstacle: the table's value V_o (8.37) or its hazard V_o - T_o (time counted once)")
    buffer: float | None = spec(None, gt=0, help="m of (8.39): every obstacle's look-ahead <= m; none: no constraint")
    candidates: tuple[float, ...] | None = spec(None, help="turn rates searched (default: the waypoint table's controls)")
    vehicle: PoseConfig = spec(PoseConfig(), help="the UAV's start pose")
    wind: float | None = spec(None, ge=0, help="wind on the UAV (sqrt(m/s)); default the waypoint table's sigma_w")
    waypoint: TargetConfig = spec(TargetConfig(), help="the waypoint")
    obstacles: tuple[PointConfig, ...] | None = spec(None, help="fixed obstacle starts (or random)")
    obstacle_sigma: float | None = spec(None, ge=0, help="obstacles' Brownian intensity; default the "
                                        "obstacle table's sigma_o")
    random: RandomConfig | None = spec(None, help="random placement per run (the study)")
    reference: ReferenceConfig = spec(ReferenceConfig(), help="the no-control reference")
    timing: TimingConfig = spec(TimingConfig(sample_time=0.5, max_time=600.0))
    substeps: int = spec(4, ge=1, le=64, help="arc points per step for the swept event check while turning")
    culling: Literal["scan", "kdtree", "none"] = spec("scan", help="how the obstacles in range are found each step")
    record_obstacles: int = spec(100, ge=0, help="single runs: record the series of at most this many obstacles")

    def validate(self) -> None:
        if (self.obstacles is None) == (self.random is None):
            raise Invalid("obstacles", "expected exactly one of obstacles (fixed starts) or random")

    def tables(self) -> list[str]:
        return [self.waypoint_table, self.obstacle_table]
