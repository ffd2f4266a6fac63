"""Schema pieces every problem shares: its grid axes and its control sets (built by ``config.build``)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..config import Invalid, spec


def check_controls(key: str, controls: tuple[float, ...]) -> None:
    """A control set: at most 100 distinct values (the kernels store control indices as int8)."""
    if len(set(controls)) != len(controls) or len(controls) > 100:
        raise Invalid(key, "expected at most 100 distinct values")


@dataclass(frozen=True)
class RadialAxisConfig:
    """A distance axis: ``points`` from ``lo`` to ``hi`` inclusive."""

    lo: float = spec(gt=0, help="smallest distance on the grid")
    hi: float = spec(gt=0, help="largest distance on the grid (R_max)")
    points: int = spec(ge=3, help="number of grid points")

    def validate(self) -> None:
        if not self.hi > self.lo:
            raise Invalid("hi", f"got {self.hi:g}; expected a value > lo = {self.lo:g}")


@dataclass(frozen=True)
class AngleAxisConfig:
    """A full-circle angle axis on [-pi, pi): give ``step`` (e.g. 5*deg) or ``points``."""

    step: float | None = spec(None, gt=0, le=math.pi, help="angle step (radians; write 5*deg)")
    points: int | None = spec(None, ge=4, help="number of points around the circle")

    def validate(self) -> None:
        if (self.step is None) == (self.points is None):
            raise Invalid("", "expected exactly one of step or points")
        if self.step is not None:
            n = 2 * math.pi / self.step
            if abs(n - round(n)) > 1e-6 * n:
                raise Invalid("step", f"got {self.step:g} rad; expected a step that divides 2*pi evenly")

    @property
    def n(self) -> int:
        return self.points if self.points is not None else int(round(2 * math.pi / self.step))
