"""The ``simulate inspection`` config (chapters 6 and 9): the table, the blues' and reds' starts,
the re-assignment modes and the switching rule's parameters."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from ...config import Invalid, spec
from ..schema import Lookup, PoseConfig, TimingConfig, check_object_steps

MODES = ("sequential", "dynamic")

Mode = Literal["sequential", "dynamic"]


@dataclass(frozen=True)
class TeamInspectionConfig:
    """``dubins-nav simulate inspection``: N blues inspecting M stochastic reds (chapters 6 and 9)."""

    scenario: Literal["inspection"]
    table: str = spec(help="one-on-one inspection table file (problem: inspection, group /)")
    blues: tuple[PoseConfig, ...] = spec(help="the blues' start poses B1, B2, ... (x, y, heading)")
    reds: tuple[PoseConfig, ...] = spec(help="the reds' start poses R1, R2, ...")
    modes: tuple[Mode, ...] = spec(MODES, help="re-assignments to simulate on the same red trajectories: "
                                   "sequential (9.20) at the start and after each inspection; dynamic: also "
                                   "the switching rule (9.27) between inspections (Fig. 9.5)")
    p: float = spec(0.05, gt=0, lt=1, help="(9.27) parameter (section 9.6.1: 0.05)")
    threshold: float | None = spec(None, ge=0, help="C_ (s): switching stops once C_k(tau^s) <= C_; default "
                                   "the table's smallest non-zero expected time (section 9.5)")
    threshold_on: Literal["tau_s", "reference"] = spec(
        "tau_s", help="compare C_ with C_k(tau^s) (the text) or with min{C_k(t), C_k(tau^s)}")
    inspect_by: Literal["any", "assigned"] = spec(
        "any", help="an inspection is any blue in a red's tail sector, or only the blue assigned to it")
    red_sigma: float | None = spec(None, ge=0, help="reds' heading noise, rad/sqrt(s) (default: the table's sigma_R)")
    red_speed: float | None = spec(None, gt=0, help="reds' speed (default: the table's v_R)")
    timing: TimingConfig = spec(TimingConfig(sample_time=0.1, max_time=3000.0))
    lookup: Lookup = spec("nearest", help="table lookup: nearest cell (the dissertation's) or linear")

    def validate(self) -> None:
        if len(set(self.modes)) != len(self.modes):
            raise Invalid("modes", f"got {list(self.modes)}; expected each mode at most once")
        for key, poses in (("blues", self.blues), ("reds", self.reds)):
            if len(poses) > 26:
                raise Invalid(key, f"got {len(poses)} poses; expected at most 26")
        # a run keeps every red's pose at every sample time (the modes share the tracks)
        check_object_steps("reds", self.timing, len(self.reds), "reds")

    def tables(self) -> list[tuple[str, str]]:
        return [(self.table, "/")]
