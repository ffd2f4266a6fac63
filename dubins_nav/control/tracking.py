"""Chapter 10's controllers: orbit the target, and orbit it while avoiding every shadow obstacle.

The shadow-avoiding control (10.25)-(10.27): evaluate the one 4-D table V(r_T, phi_T, r_i, phi_i)
for every shadow obstacle i and fly the table's control of the obstacle of largest value (the
control minimises that obstacle's value: min_u max_i V). Inside a shadow, or when an obstacle is
within D (the text's "max V = M": V = M on the penalty set; the running cost (r_T - d)^2 can carry
V above M elsewhere, so the test is on the set itself), fly the escape pure pursuit (10.28) to the
target, whose position no shadow covers. Beyond the tables' r_T range (where a reflecting chain
knows nothing of the way back) both controllers fly that pursuit too. Obstacles beyond the table's
r_o range do not matter;
with none in range the orbit table flies. The orbit (circumnavigation) controller is the 2-D
table on (r_T, phi_T) alone: the baseline that ignores shadows.

Tables are read by nearest cell (the dissertation's way) or multilinear interpolation.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..grid import Grid
from ..problems import tracking
from ..kinematics import wrap


@dataclass(frozen=True, eq=False)
class TrackingTable:
    """One tracking table: ``value`` and ``control`` (rad/s) over ``grid`` ((r_T, phi_T) for
    ``kind`` orbit, (r_T, phi_T, r_o, phi_o) for shadow), and the model it was solved with."""

    grid: Grid
    value: np.ndarray
    control: np.ndarray
    kind: str
    v: float
    u_max: float
    d: float
    D: float
    penalty: float
    source: str = ""

    @property
    def r_o_max(self) -> float:
        """The largest obstacle distance the table holds (m); inf for the orbit table."""
        return self.grid.axes[2].hi if self.kind == "shadow" else np.inf


def load_tracking_table(path: str | Path) -> TrackingTable:
    """The tracking table file ``path`` (TableError if missing or another problem's)."""
    from ..tables import Table

    t = Table(path, problem=tracking.NAME)
    cfg = t.config  # the stored config, checked against the table when it was opened
    m = cfg.model
    return TrackingTable(t.grid, t.array("value").astype(float), t.array("control").astype(float), cfg.table,
                         m.v, m.u_max, m.d, m.D, m.penalty, str(path))


_CACHE: dict[tuple[str, int], TrackingTable] = {}


def cached_tracking_table(path: str | Path) -> TrackingTable:
    """``load_tracking_table`` once per process and file version (Monte Carlo workers reuse it)."""
    p = Path(path)
    key = (str(p.resolve()), p.stat().st_mtime_ns if p.exists() else -1)
    if key not in _CACHE:
        _CACHE[key] = load_tracking_table(p)
    return _CACHE[key]


@dataclass(frozen=True)
class TrackingDecision:
    """A turn rate (rad/s), how it was chosen (``orbit``, ``avoid`` or ``escape``), the largest
    obstacle value max_i V (nan when no obstacle was in range) and that obstacle's index (-1)."""

    u: float
    mode: str
    V_max: float = np.nan
    index: int = -1


def relative(pose, points) -> tuple[np.ndarray, np.ndarray]:
    """(r, phi) of ground points (..., 2) from the UAV pose (x, y, theta): distance (m) and bearing
    to them from the heading, in [-pi, pi) (10.8)-(10.11)."""
    p = np.asarray(points, dtype=float)
    dx, dy = p[..., 0] - pose[0], p[..., 1] - pose[1]
    return np.hypot(dx, dy), wrap(np.arctan2(dy, dx) - pose[2])


def escape_control(phi_T: float, u_max: float) -> float:
    """(10.28): pure pursuit of the target, +u_max when it is to the left (phi_T in (0, pi)),
    -u_max when to the right ([-pi, 0)), 0 when dead ahead."""
    if phi_T > 0:
        return u_max
    if phi_T < 0:
        return -u_max
    return 0.0


def _lookup(table: TrackingTable, points: np.ndarray, method: str) -> tuple[np.ndarray, np.ndarray]:
    if method == "nearest":
        idx = table.grid.nearest(points)
        return table.value[idx], table.control[idx]
    return table.grid.lookup(table.value, points, "linear"), table.grid.lookup(table.control, points, "linear")


def orbit_control(orbit: TrackingTable, pose, target, method: str = "nearest") -> TrackingDecision:
    """The circumnavigation control: the orbit table's control at the target's (r_T, phi_T);
    beyond the table's r_T range, the pure pursuit (10.28) back towards it."""
    r, phi = relative(pose, target)
    if r > orbit.grid.axes[0].hi:
        return TrackingDecision(escape_control(float(phi), orbit.u_max), "escape")
    _, u = _lookup(orbit, np.array([[r, phi]]), method)
    return TrackingDecision(float(np.clip(u[0], -orbit.u_max, orbit.u_max)), "orbit")


def shadow_avoiding_control(avoid: TrackingTable, orbit: TrackingTable, pose, target, obstacles: np.ndarray,
                            in_shadow: bool, method: str = "nearest") -> TrackingDecision:
    """(10.27): the 4-D table's control of the obstacle of largest value (10.26) among the shadow
    obstacles (N, 2) within the table's range; the escape (10.28) when ``in_shadow`` or that value
    is M; the orbit table when no obstacle is in range."""
    r_T, phi_T = relative(pose, target)
    if in_shadow or r_T > avoid.grid.axes[0].hi:
        return TrackingDecision(escape_control(float(phi_T), avoid.u_max), "escape")
    r_o, phi_o = relative(pose, obstacles) if len(obstacles) else (np.zeros(0), np.zeros(0))
    near = np.flatnonzero(r_o <= avoid.r_o_max)
    if len(near) == 0:
        return orbit_control(orbit, pose, target, method)
    pts = np.column_stack([np.full(len(near), r_T), np.full(len(near), phi_T), r_o[near], phi_o[near]])
    V, U = _lookup(avoid, pts, method)
    i = int(np.argmax(V))
    hit = np.flatnonzero(r_o[near] <= avoid.D)
    if len(hit):  # "max V = M": an obstacle in the penalty set (V = M there)
        k = int(hit[0])
        return TrackingDecision(escape_control(float(phi_T), avoid.u_max), "escape", float(avoid.penalty), int(near[k]))
    return TrackingDecision(float(np.clip(U[i], -avoid.u_max, avoid.u_max)), "avoid", float(V[i]), int(near[i]))
