"""One mode of one run: inspections (9.7), re-assignments (9.20)-(9.27) and the blues' motion
at every sample time (the loop of Fig. 9.5).

``simulate_mode`` runs the step body ``_Mode.step`` (Python: the assignment's scipy solves, the
events, the record) only at the steps where the assignment may change, and the compiled step loop
``compiled.advance`` over the steps between them (see there); a recorded run runs the body at every
step (its series rows are Python dicts anyway). ``reference.simulate_mode`` is the Python loop the
tests hold it equal to.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ...control.assignment import Assignment, assignment_cost, reassign
from ...control.lookahead import table_control, table_values
from ...control.roles import RoleTable
from ..engine import Series
from ...kinematics import arc_step, relative_state
from .record import assignment_label, record_step
from .schema import TeamInspectionConfig
from .world import pose_array

OUTCOMES = ("complete", "timeout")


def inspections(rel: np.ndarray, sector, alive: np.ndarray, allowed: np.ndarray | None = None):
    """The reds inspected now: ``[(red, blue)]`` for every alive red with a blue in its tail sector (9.7).

    Args:
        rel: (N, M, 3) relative states (r, phi, alpha) of every red seen from every blue.
        sector: the table's tail sector (``contains(r, phi, alpha)``).
        alive: (M,) reds still to inspect.
        allowed: optional (N, M) mask of the (blue, red) pairs that may inspect (``inspect_by: assigned``).

    Returns:
        Pairs in red order; the inspecting blue is the lowest-numbered one in the sector.
    """
    inside = sector.contains(rel[..., 0], rel[..., 1], rel[..., 2]) & alive[None, :]
    if allowed is not None:
        inside &= allowed
    return [(int(i), int(np.argmax(inside[:, i]))) for i in np.flatnonzero(inside.any(axis=0))]


def switch_bound(cost0: float, threshold: float, p: float) -> int:
    """Most switches (9.27) can make between two inspections when the interval starts at cost ``cost0``.

    Each switch needs ``C_m(t) <= (1 - p) min{C_k(t), C_k(tau^s)} <= (1 - p) C_k(tau^s)``, and the new
    ``C(tau^s)`` is that ``C_m(t)``; so after ``s`` switches ``C(tau^s) <= (1 - p)^s cost0``, and switching
    stops once ``C(tau^s) <= C_`` (section 9.5). Hence ``s <= ceil(log(cost0 / C_) / -log(1 - p))`` (for
    ``threshold_on: tau_s``; the ``reference`` reading stops no later). ``threshold = 0`` gives no bound.
    """
    if not math.isfinite(cost0) or threshold <= 0:
        return math.inf if cost0 > threshold else 0
    if cost0 <= threshold:
        return 0
    return math.ceil(math.log(cost0 / threshold) / -math.log1p(-p))


def switch_record(T: np.ndarray, before: Assignment, current: Assignment, t: float, cols, blue_names,
                  red_names, interval: int) -> dict:
    """The row of ``ModeRun.switches`` for a switch at time ``t`` (s) from ``before`` to
    ``current`` under the expected times ``T``: the assignments, the old one's cost now and at its
    switch, the new cost, the relative improvement on the lower of the two, the interval."""
    now = assignment_cost(T, before.pairs)
    ref = min(now, before.cost)
    return {"time": t, "from": assignment_label(before.pairs, cols, blue_names, red_names),
            "to": assignment_label(current.pairs, cols, blue_names, red_names),
            "cost_now": now, "cost_at_switch": before.cost, "new_cost": current.cost,
            "improvement": (ref - current.cost) / ref if math.isfinite(ref) else 1.0, "interval": interval}


@dataclass
class ModeRun:
    """What one mode did in one run: summary columns (unprefixed), events, series rows."""

    summary: dict
    inspections: list[dict] = field(default_factory=list)
    switches: list[dict] = field(default_factory=list)


class _Mode:
    """The state of one mode of one run between steps, and the step body of the loop of Fig. 9.5
    (``reference.simulate_mode``'s, statement for statement)."""

    def __init__(self, cfg: TeamInspectionConfig, tbl: RoleTable, tracks, mode: str, threshold: float,
                 series: Series | None):
        self.cfg, self.tbl, self.tracks, self.mode, self.threshold, self.series = cfg, tbl, tracks, mode, threshold, series
        self.model, self.sector = tbl.role.model, tbl.role.sector
        self.dt = cfg.timing.sample_time
        self.steps = int(round(cfg.timing.max_time / self.dt))
        self.B = pose_array(cfg.blues)
        self.n, self.m = len(self.B), len(cfg.reds)
        self.blue_names = [f"B{j + 1}" for j in range(self.n)]
        self.red_names = [f"R{i + 1}" for i in range(self.m)]
        self.alive = np.ones(self.m, dtype=bool)
        self.current: Assignment | None = None
        self.cols = np.arange(self.m)
        self.target = np.zeros(self.n, dtype=np.int64)
        self.run = ModeRun({})
        self.per_interval = [0]
        self.costs_after: list[float] = []
        self.cost0 = math.nan

    def step(self, k: int) -> bool:
        """Step ``k``; True when the loop ends here (every red inspected, or the last step)."""
        cfg, tbl, mode, series = self.cfg, self.tbl, self.mode, self.series
        n, m, B = self.n, self.m, self.B
        alive, run, per_interval, costs_after = self.alive, self.run, self.per_interval, self.costs_after
        blue_names, red_names = self.blue_names, self.red_names
        t = k * self.dt
        R = self.tracks.at(k)
        rel = relative_state(B[:, None, :], R[None, :, :])
        allowed = None
        if cfg.inspect_by == "assigned":
            allowed = np.zeros((n, m), dtype=bool)
            if self.current is not None:
                for j, i in self.current.pairs:
                    allowed[j, self.cols[i]] = True
        found = inspections(rel, self.sector, alive, allowed)
        for i, j in found:
            alive[i] = False
            run.inspections.append({"time": t, "red": red_names[i], "blue": blue_names[j],
                                    "switches_before": per_interval[-1]})
            per_interval.append(0)
        if not alive.any():
            costs_after.extend([math.nan] * len(found))
            record_step(series, mode, t, B, np.zeros(n), R, alive, None, self.cols, None, None, blue_names, red_names)
            return True
        cols = self.cols = np.flatnonzero(alive)
        current = self.current
        fresh = current is None or bool(found)
        if fresh or mode == "dynamic" or series is not None:
            T, _ = table_values(tbl, rel[:, cols].reshape(-1, 3), cfg.lookup)
            T = T.reshape(n, len(cols))
        before, switched = current, False
        if fresh or mode == "dynamic":
            current, switched = reassign(T, current, mode, cfg.p, self.threshold, fresh,
                                         threshold_on=cfg.threshold_on)
            self.current = current
        if fresh:
            if before is None:
                self.cost0 = current.cost
            else:
                costs_after.extend([current.cost] * len(found))
        if switched:
            run.switches.append(switch_record(T, before, current, t, cols, blue_names, red_names, len(per_interval)))
            per_interval[-1] += 1
        target = self.target = np.array([cols[i] for _, i in current.pairs], dtype=np.int64)
        # the tail sector is the grid's first row, whose cells are terminal: table_control reads them
        # with terminal_control (the least expected next T + H), not the stored placeholder
        u = table_control(tbl, rel[np.arange(n), target], cfg.lookup)
        record_step(series, mode, t, B, u, R, alive, current, cols, T if series is not None else None,
                target, blue_names, red_names)
        if k == self.steps:
            return True
        x, y, th = arc_step(B[:, 0], B[:, 1], B[:, 2], self.model.v_self, u, self.dt)
        self.B = np.stack([x, y, th], axis=1)
        return False

    def summary(self) -> ModeRun:
        """The mode's ``ModeRun`` once the loop has ended."""
        return summarise(self.cfg, self.run, self.alive, self.cost0, self.costs_after, self.per_interval)


def summarise(cfg: TeamInspectionConfig, run: ModeRun, alive: np.ndarray, cost0: float,
              costs_after: list[float], per_interval: list[int]) -> ModeRun:
    """``run`` with its summary row set: the outcome and time, each inspection's time, red and
    blue, the assignment's cost at the start and after each inspection, the switches in all and
    per interval between inspections (``alive``: the reds not inspected, (M,) bool)."""
    m = len(alive)
    complete = not alive.any()
    s: dict = {"outcome": "complete" if complete else "timeout",
               "time": run.inspections[-1]["time"] if complete else cfg.timing.max_time,
               "inspected": len(run.inspections)}
    for k in range(m):
        ev = run.inspections[k] if k < len(run.inspections) else None
        s[f"t{k + 1}"] = ev["time"] if ev else math.nan
        s[f"red{k + 1}"] = ev["red"] if ev else ""
        s[f"blue{k + 1}"] = ev["blue"] if ev else ""
    s["cost0"] = cost0
    for k in range(m - 1):
        s[f"cost{k + 1}"] = costs_after[k] if k < len(costs_after) else math.nan
    s["switches"] = len(run.switches)
    s["max_switches"] = max(per_interval[:m]) if per_interval else 0
    for k in range(m):
        s[f"switches{k + 1}"] = per_interval[k] if k < len(per_interval) else 0
    run.summary = s
    return run


def simulate_mode(cfg: TeamInspectionConfig, tbl: RoleTable, tracks, mode: str, threshold: float,
                  series: Series | None = None) -> ModeRun:
    """Simulate one re-assignment ``mode`` against the reds of ``tracks`` (``world.TrackArray``; the
    loop of Fig. 9.5).

    At every sample time: detect inspections (9.7); compute ``V_{j,i}(t)`` of every blue to every red left
    (only when needed: at the start, after an inspection, in dynamic mode, or when recording); re-assign
    (:func:`~dubins_nav.control.assignment.reassign`); each blue takes the table control toward its red;
    the blues move along exact arcs over the step. The steps at which the assignment stays are flown
    by the compiled ``compiled.advance`` (not when recording).
    """
    from . import compiled

    st = _Mode(cfg, tbl, tracks, mode, threshold, series)
    fast = series is None and st.n > 0
    if fast:
        tab = compiled.pack_cached(tbl)
        s = st.sector
        args = (mode == "dynamic", float(cfg.p), float(threshold), cfg.threshold_on == "reference",
                cfg.inspect_by == "assigned", cfg.lookup == "linear", float(s.r_min), float(s.r_max),
                float(s.phi_max), float(s.alpha_max), float(st.model.v_self), float(st.dt))
    k = 0
    while not st.step(k):
        k += 1
        if not fast:
            continue
        B = np.ascontiguousarray(st.B, dtype=float)
        while True:
            k, why = compiled.advance(tab, B, tracks.poses, k, st.steps, st.alive, st.target,
                                      float(st.current.cost), *args)
            if why != compiled.TRACKS:
                break
            tracks.at(k)  # extend the tracks, then go on
        st.B = B
    return st.summary()
