"""A run's world: the start poses, the reds' tracks (drawn once per run, shared by every mode) and
the switching threshold C_ of the table."""

from __future__ import annotations

import numpy as np

from ...control.assignment import switching_threshold
from ...control.roles import RoleTable
from ..schema import PoseConfig
from ...kinematics import arc_step, heading_noise
from .schema import TeamInspectionConfig


def pose_array(poses: tuple[PoseConfig, ...]) -> np.ndarray:
    return np.array([[p.x, p.y, p.heading] for p in poses], dtype=float).reshape(-1, 3)


class RedTracks:
    """The reds' poses at every sample time, drawn on demand from one generator and kept.

    (9.8)-(9.10): straight exact motion at ``v`` over each step, then the Euler-Maruyama heading step
    ``theta += sigma sqrt(dt) xi``. Every red moves at every step, also after it is inspected, so the
    draws (and so every red's trajectory) never depend on what the blues do.
    """

    def __init__(self, start: np.ndarray, v: float, sigma: float, dt: float, rng: np.random.Generator):
        self.v, self.sigma, self.dt, self.rng = v, sigma, dt, rng
        self._poses = [np.array(start, dtype=float)]

    def at(self, k: int) -> np.ndarray:
        """(M, 3) poses at step ``k`` (time ``k * dt``)."""
        while len(self._poses) <= k:
            R = self._poses[-1]
            x, y, th = arc_step(R[:, 0], R[:, 1], R[:, 2], self.v, 0.0, self.dt)
            self._poses.append(np.stack([x, y, heading_noise(th, self.sigma, self.dt, self.rng)], axis=1))
        return self._poses[k]


class TrackArray:
    """``RedTracks`` as one array the compiled loop reads: the reds' poses ``poses`` (K, M, 3) of the
    steps drawn so far, extended ``chunk`` steps at a time by ``compiled.red_tracks`` from the same
    generator (the same normals in the same order, so the same poses to the bits as ``RedTracks``:
    tests/test_run_loops.py)."""

    def __init__(self, start: np.ndarray, v: float, sigma: float, dt: float, rng: np.random.Generator,
                 chunk: int = 1024):
        self.v, self.sigma, self.dt, self.rng, self.chunk = float(v), float(sigma), float(dt), rng, chunk
        self.poses = np.ascontiguousarray(np.array(start, dtype=float).reshape(1, -1, 3))

    def at(self, k: int) -> np.ndarray:
        """(M, 3) poses at step ``k`` (time ``k * dt``)."""
        from .compiled import red_tracks

        while self.poses.shape[0] <= k:
            m = self.poses.shape[1]
            more = red_tracks(self.poses[-1], self.v, self.sigma, self.dt, self.rng.standard_normal((self.chunk, m)))
            self.poses = np.concatenate([self.poses, more[1:]])
        return self.poses[k]


_THRESHOLDS: dict[str, float] = {}


def threshold_of(cfg: TeamInspectionConfig, tbl: RoleTable) -> float:
    """C_ of section 9.5: ``cfg.threshold``, or the table's smallest non-zero expected time."""
    if cfg.threshold is not None:
        return cfg.threshold
    if tbl.source not in _THRESHOLDS:
        _THRESHOLDS[tbl.source] = switching_threshold(tbl.time)
    return _THRESHOLDS[tbl.source]
