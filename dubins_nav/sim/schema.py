"""Pieces every scenario config shares (built and validated by ``config.build``)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from ..config import Invalid, spec


@dataclass(frozen=True)
class PoseConfig:
    """A start pose in the world frame: position and heading (radians; write 90*deg)."""

    x: float = spec(0.0, help="x position")
    y: float = spec(0.0, help="y position")
    heading: float = spec(0.0, help="heading from the x axis (radians)")


def check_range(key: str, pair: tuple[float, ...], lo: float | None = None) -> None:
    """A ``[lo, hi]`` pair with lo < hi (and lo >= ``lo`` when given)."""
    if len(pair) != 2 or not pair[0] < pair[1]:
        raise Invalid(key, f"got {list(pair)}; expected [lo, hi] with lo < hi")
    if lo is not None and pair[0] < lo:
        raise Invalid(key, f"got {list(pair)}; expected lo >= {lo:g}")


@dataclass(frozen=True)
class RelativeStartConfig:
    """Random starts of the other vehicle(s) relative to blue, drawn uniformly per run: distance r,
    bearing phi from blue's heading, heading difference alpha (radians). Draws inside a tail
    sector or collision disc (either way) are redrawn."""

    r: tuple[float, ...] = spec(help="[lo, hi] distance from blue")
    phi: tuple[float, ...] = spec((-math.pi, math.pi), help="[lo, hi] bearing from blue's heading")
    alpha: tuple[float, ...] = spec((-math.pi, math.pi), help="[lo, hi] heading minus blue's")
    count: int = spec(1, ge=1, help="how many (intercept: the number of reds)")
    separation: float = spec(0.0, ge=0, help="least distance between any two of them")

    def validate(self) -> None:
        check_range("r", self.r, lo=0.0)
        check_range("phi", self.phi)
        check_range("alpha", self.alpha)


MAX_STEPS = 1_000_000  # samples per run (the paper's longest runs take 30,000)
# steps x moving objects (obstacles, reds) of one run: runs preallocate 8-32 bytes per object
# and step (noise, trajectories), so this keeps a run (and each worker) within about 320 MB;
# the paper's largest is 1,200 steps x 50 obstacles
MAX_OBJECT_STEPS = 10_000_000


@dataclass(frozen=True)
class TimingConfig:
    """Sample time (the control is held over it; events are checked at its ends) and time limit."""

    sample_time: float = spec(0.1, gt=0, help="seconds between control decisions")
    max_time: float = spec(300.0, gt=0, help="a run ends as a timeout after this many seconds")

    def validate(self) -> None:
        if self.sample_time > self.max_time:
            raise Invalid("sample_time", f"got {self.sample_time:g}; expected <= max_time = {self.max_time:g}")
        if self.max_time / self.sample_time > MAX_STEPS:
            raise Invalid("max_time", f"got {self.max_time:g} s at sample_time {self.sample_time:g} s, "
                          f"{self.max_time / self.sample_time:.3g} steps; expected at most {MAX_STEPS:,} steps "
                          "per run (runs preallocate their steps)")


def max_steps(timing: TimingConfig) -> int:
    """The most sample steps a run of ``timing`` takes (max_time / sample_time, rounded up)."""
    return int(math.ceil(timing.max_time / timing.sample_time - 1e-9))


def check_object_steps(key: str, timing: TimingConfig, objects: int, what: str) -> None:
    """Invalid naming ``key`` when ``objects`` moving ``what`` over the run's steps exceed
    MAX_OBJECT_STEPS (checked before a run preallocates them)."""
    steps = max_steps(timing)
    if steps * objects > MAX_OBJECT_STEPS:
        raise Invalid(key, f"got {objects:,} {what} over {steps:,} steps (timing.max_time / timing.sample_time), "
                      f"{steps * objects:.3g} object-steps; expected at most {MAX_OBJECT_STEPS:,} (a run "
                      "preallocates its objects' motion for every step): fewer objects or a shorter max_time")


Lookup = Literal["nearest", "linear"]


@dataclass(frozen=True)
class PointConfig:
    """A fixed obstacle centre (world frame)."""

    x: float = spec(help="x position")
    y: float = spec(help="y position")


@dataclass(frozen=True)
class AreaConfig:
    """A rectangle [x0, x1] x [y0, y1] (world frame)."""

    x: tuple[float, ...] = spec((-10.0, 10.0), help="[lo, hi]")
    y: tuple[float, ...] = spec((-10.0, 10.0), help="[lo, hi]")

    def validate(self) -> None:
        check_range("x", self.x)
        check_range("y", self.y)

    @property
    def size(self) -> float:
        return (self.x[1] - self.x[0]) * (self.y[1] - self.y[0])
