"""One planar (r, phi) table of chapters 5 and 8 loaded for the composed controllers.

The chain model (speed, relative noise, ends, running cost, controls) comes from the table's own
stored config, so a look-ahead uses exactly the chain the table was solved with:

- waypoint (5.15) deterministic or (8.18) wind: value = expected time (s), running cost 1 s,
  reflective at R_max, target r_w <= R_min (the first row);
- obstacle ``hazard`` (5.24): value = H, no running cost, absorbing with H = 0 beyond R_max;
- obstacle ``safe`` (8.31): value = time to the safe configuration + M P(collision), running
  cost 1 s, reflective at R_max.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..grid import Grid
from ..mca.chain import End
from ..problems import obstacle, waypoint
from ..mca.model import LocalModel

PLANAR_PROBLEMS = (waypoint.NAME, obstacle.NAME)


@dataclass(frozen=True, eq=False)
class PlanarTable:
    """The value of one planar table and its chain.

    ``value`` (n_r, n_phi) float64; ``v`` the vehicle speed; ``sigma`` the relative noise intensity
    of the chain (sqrt(m/s)); ``hi_end`` what the chain does beyond R_max (the lower end reflects
    in every planar problem); ``cost`` the running cost rate (1 for time tables, 0 for H);
    ``controls`` the table's turn rates; ``kind`` waypoint, hazard or safe; ``radius`` the
    obstacle radius d (obstacle tables) or R_min (waypoint); ``penalty`` M (0 for waypoints);
    ``sigma_o`` the obstacle's own Brownian intensity (obstacle tables; 0 for waypoints);
    ``local_model`` the problem's ``local_model`` of the table's chain (v, sigma, hi_end, cost and
    controls are read from it)."""

    grid: Grid
    value: np.ndarray
    v: float
    sigma: float
    hi_end: End
    cost: float
    controls: tuple[float, ...]
    kind: str
    radius: float
    penalty: float
    u_max: float
    sigma_o: float = 0.0
    source: str = ""
    local_model: LocalModel | None = None

    @property
    def r_max(self) -> float:
        return self.grid.axes[0].hi


def load_planar_table(path: str | Path, dataset: str = "value") -> PlanarTable:
    """The table file ``path`` (TableError if missing or not a waypoint/obstacle table).

    ``dataset="hazard"`` (obstacle tables) loads V - T = M P(collision) of the table's policy
    instead of its value, with no running cost: the safe table without its time to safety."""
    from ..problems import get
    from ..tables import Table, TableError

    t = Table(path)
    if t.problem not in PLANAR_PROBLEMS:
        raise TableError(f"{path}: a {t.problem!r} table; this controller needs a waypoint or obstacle table")
    cfg = t.config  # the stored config, checked against the table when it was opened
    m = cfg.model
    if dataset not in ("value", "hazard") or (dataset == "hazard" and t.problem != obstacle.NAME):
        raise TableError(f"{path}: cannot use dataset {dataset!r} (value, or hazard of an obstacle table)")
    value = t.array(dataset, "/").astype(float)
    if not np.all(np.isfinite(value)):
        raise TableError(f"{path}: value has non-finite cells (a deterministic waypoint table whose "
                         "simulation did not arrive: raise model.max_time and solve again)")
    lm = get(t.problem).local_model(cfg)  # the chain: speed, noise, ends, running cost
    (blk,) = lm.blocks
    sigma, hi_end = blk.sigma, lm.ends[0][1]
    cost = blk.cost if dataset == "value" else 0.0  # the hazard V - T has no running cost
    if t.problem == waypoint.NAME:
        kind, radius, penalty = waypoint.NAME, cfg.grid.r.lo, 0.0
    else:
        kind, radius, penalty = m.objective, m.d, m.penalty
    sigma_o = float(getattr(m, "sigma_o", 0.0))
    return PlanarTable(t.grid, value, float(blk.v), float(sigma), hi_end, float(cost), tuple(lm.controls), kind,
                       float(radius), float(penalty), float(m.u_max), sigma_o, str(path), lm)


_CACHE: dict[tuple[str, int, str], PlanarTable] = {}


def cached_planar_table(path: str | Path, dataset: str = "value") -> PlanarTable:
    """``load_planar_table`` once per process and file version (Monte Carlo workers reuse it)."""
    p = Path(path)
    key = (str(p.resolve()), p.stat().st_mtime_ns if p.exists() else -1, dataset)
    if key not in _CACHE:
        _CACHE[key] = load_planar_table(p, dataset)
    return _CACHE[key]
