"""One table group of a relative (r, phi, alpha) problem, loaded for controllers.

The chain model (speeds, noise, controls) comes from the table's own stored config, so a
controller's look-ahead uses exactly the chain the table was solved with.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..grid import Grid
from ..problems import inspection, tailchase
from ..mca.model import LocalModel
from ..problems.relative import Role

RELATIVE_PROBLEMS = (tailchase.NAME, inspection.NAME)


@dataclass(frozen=True, eq=False)
class RoleTable:
    """Lookup arrays of one role over ``grid`` (float64 copies of the stored float32):
    ``value``, ``time`` (s), ``hazard`` (= value - time), ``control`` (rad/s), and the boolean
    ``target`` and ``avoid`` masks; ``role`` the chain model and sets; ``penalty`` M;
    ``local_model`` the chain's local model (the problem's ``local_model``)."""

    grid: Grid
    role: Role
    value: np.ndarray
    time: np.ndarray
    hazard: np.ndarray
    control: np.ndarray
    target: np.ndarray
    avoid: np.ndarray
    penalty: float
    source: str = ""
    local_model: LocalModel | None = None


def load_role_table(path: str | Path, group: str) -> RoleTable:
    """Group ``group`` of the table file ``path`` (TableError if missing or not a relative table)."""
    from ..problems import get
    from ..tables import Table, TableError

    t = Table(path)
    if t.problem not in RELATIVE_PROBLEMS:
        raise TableError(f"{path}: a {t.problem!r} table; this controller needs one of "
                         f"{', '.join(RELATIVE_PROBLEMS)}")
    if group not in t.datasets:
        raise TableError(f"{path}: no group {group!r} (has {', '.join(t.datasets)}); solve it again "
                         "with this version if the group is new")
    cfg = t.config  # checked against the table on open
    role = get(t.problem).role(cfg, group)
    arr = {n: t.array(n, group).astype(float) for n in ("value", "time", "hazard", "control")}
    target = _mask(t, group, "target", lambda: get(t.problem).sets(cfg, t.grid).target)
    avoid = _mask(t, group, "avoid", lambda: get(t.problem).sets(cfg, t.grid).avoid)
    return RoleTable(t.grid, role, arr["value"], arr["time"], arr["hazard"], arr["control"], target,
                     avoid, float(cfg.model.penalty),
                     f"{path}:{group}", get(t.problem).local_model(cfg, group))


def _mask(t, group, name, fallback) -> np.ndarray:
    if name in t.datasets[group]:
        return t.array(name, group).astype(bool)
    return np.asarray(fallback(), dtype=bool)


_CACHE: dict[tuple[str, str, int], RoleTable] = {}


def cached_role_table(path: str | Path, group: str) -> RoleTable:
    """``load_role_table`` once per process and file version (Monte Carlo workers reuse it)."""
    p = Path(path)
    key = (str(p.resolve()), group, p.stat().st_mtime_ns if p.exists() else -1)
    if key not in _CACHE:
        _CACHE[key] = load_role_table(p, group)
    return _CACHE[key]
