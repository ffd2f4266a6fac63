"""The Python step loop of one mode of one run, as the scenario flew it before its loop was compiled:
kept as the reference of tests/test_run_loops.py (``loop.simulate_mode`` must give the same
``ModeRun``), not used by ``simulate``."""

from __future__ import annotations

import math

import numpy as np

from ...control.assignment import Assignment, reassign
from ...control.lookahead import table_control, table_values
from ...control.roles import RoleTable
from ..engine import Series
from ...kinematics import arc_step, relative_state
from .loop import ModeRun, inspections, summarise, switch_record
from .record import record_step
from .schema import TeamInspectionConfig
from .world import RedTracks, pose_array


def simulate_mode(cfg: TeamInspectionConfig, tbl: RoleTable, tracks: RedTracks, mode: str, threshold: float,
                  series: Series | None = None) -> ModeRun:
    """Simulate one re-assignment ``mode`` against the reds of ``tracks`` (the loop of Fig. 9.5).

    At every sample time: detect inspections (9.7); compute ``V_{j,i}(t)`` of every blue to every red left
    (only when needed: at the start, after an inspection, in dynamic mode, or when recording); re-assign
    (:func:`~dubins_nav.control.assignment.reassign`); each blue takes the table control toward its red;
    the blues move along exact arcs over the step.
    """
    model, sector = tbl.role.model, tbl.role.sector
    dt = cfg.timing.sample_time
    steps = int(round(cfg.timing.max_time / dt))
    B = pose_array(cfg.blues)
    n, m = len(B), len(cfg.reds)
    blue_names = [f"B{j + 1}" for j in range(n)]
    red_names = [f"R{i + 1}" for i in range(m)]
    alive = np.ones(m, dtype=bool)
    current: Assignment | None = None
    cols = np.arange(m)
    run = ModeRun({})
    per_interval = [0]
    costs_after: list[float] = []
    cost0 = math.nan
    t = 0.0
    for k in range(steps + 1):
        t = k * dt
        R = tracks.at(k)
        rel = relative_state(B[:, None, :], R[None, :, :])
        allowed = None
        if cfg.inspect_by == "assigned":
            allowed = np.zeros((n, m), dtype=bool)
            if current is not None:
                for j, i in current.pairs:
                    allowed[j, cols[i]] = True
        found = inspections(rel, sector, alive, allowed)
        for i, j in found:
            alive[i] = False
            run.inspections.append({"time": t, "red": red_names[i], "blue": blue_names[j],
                                    "switches_before": per_interval[-1]})
            per_interval.append(0)
        if not alive.any():
            costs_after.extend([math.nan] * len(found))
            record_step(series, mode, t, B, np.zeros(n), R, alive, None, cols, None, None, blue_names, red_names)
            break
        cols = np.flatnonzero(alive)
        fresh = current is None or bool(found)
        if fresh or mode == "dynamic" or series is not None:
            T, _ = table_values(tbl, rel[:, cols].reshape(-1, 3), cfg.lookup)
            T = T.reshape(n, len(cols))
        before, switched = current, False
        if fresh or mode == "dynamic":
            current, switched = reassign(T, current, mode, cfg.p, threshold, fresh, threshold_on=cfg.threshold_on)
        if fresh:
            if before is None:
                cost0 = current.cost
            else:
                costs_after.extend([current.cost] * len(found))
        if switched:
            run.switches.append(switch_record(T, before, current, t, cols, blue_names, red_names, len(per_interval)))
            per_interval[-1] += 1
        target = np.array([cols[i] for _, i in current.pairs])
        # the tail sector is the grid's first row, whose cells are terminal: table_control reads them
        # with terminal_control (the least expected next T + H), not the stored placeholder
        u = table_control(tbl, rel[np.arange(n), target], cfg.lookup)
        record_step(series, mode, t, B, u, R, alive, current, cols, T if series is not None else None,
                target, blue_names, red_names)
        if k == steps:
            break
        x, y, th = arc_step(B[:, 0], B[:, 1], B[:, 2], model.v_self, u, dt)
        B = np.stack([x, y, th], axis=1)
    return summarise(cfg, run, alive, cost0, costs_after, per_interval)
