"""The controllers as a library: load a table, build a controller, call it with the current state.

Each controller is a small frozen object built from table files by ``from_table``/``from_tables``
and called with world-frame poses (x, y in the table's length unit, heading in radians from the x
axis); it returns a frozen decision record whose ``u`` is the turn rate (rad/s) to hold over the
next sample time, with the values the decision used. Nothing here simulates: the caller flies its
own vehicle model and its own loop (``examples/own_loop.py``). docs/control.md describes the API.

- ``InterceptController``: blue among N reds on a tail-chase table, the one-step look-ahead
  (7.48)-(7.49) (section 7.5), or the one-on-one control toward the red of least expected time.
- ``ObstacleNavigator``: to a waypoint among obstacles, the composition (5.35)-(5.38) with a hazard
  table or (8.37)-(8.41) with a safe-configuration table.
- ``TeamController``: N blues inspecting M reds, the min-max assignment (9.20)-(9.25) with the
  switching rule (9.27) (Fig. 9.5), each blue on the inspection table's control (9.17).
- ``SearchNavigator``: chapter 11, one 4-D table for every obstacle (11.55), the multi-step search
  BFS/DFS/BFSC (11.57)-(11.63), the one-step look-ahead or the max-hazard control (11.56).
- ``ShadowTracker``: chapter 10, orbit a ground target and keep out of the buildings' shadows
  (10.25)-(10.28).

This module is the only place that calls into the controller and kernel modules: the decisions are
theirs (the functions the scenario runners use), this layer adds loading, checks and the records.
Bad input raises ``TableError`` (a table of the wrong problem or kind, naming the file and what was
expected) or ``ValueError`` (any other bad argument: NaN, inf, a wrong shape or type, too many
items, an option out of range, naming the argument), by the checks of ``control.arguments``.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from functools import partial
from pathlib import Path

import numpy as np
from numba import njit

from . import compiled as _compiled
from ..tables import Table, TableError
from . import arguments as _arg
from . import assignment as _assignment
from . import composition as _composition
from . import lookahead as _lookahead
from . import navigation as _navigation
from . import tracking as _tracking
from .planar import PlanarTable, load_planar_table
from .roles import RoleTable, load_role_table

__all__ = ["InterceptController", "InterceptDecision", "ObstacleNavigator", "ObstacleDecision", "TeamController",
           "TeamDecision", "SearchNavigator", "SearchDecision", "ShadowTracker", "ShadowTrackerDecision",
           "SECTION_7_5_CANDIDATES", "TableError"]

SECTION_7_5_CANDIDATES = tuple(round(-0.5 + 0.1 * k, 10) for k in range(11))
"""The look-ahead's turn rates of section 7.5: -0.5 to 0.5 rad/s in steps of 0.1."""

LOOKUPS = ("nearest", "linear")


# ---------------------------------------------------------------- input checks (control/arguments.py)

def _problem(name: str, path, expected: tuple[str, ...], who: str, how: str) -> Table:
    """Open the table file ``path`` (argument ``name``) and require one of the ``expected``
    problems (TableError naming the file; ValueError for a path that is not one)."""
    t = Table(_arg.path(name, path))
    if t.problem not in expected:
        raise TableError(f"{path}: a {t.problem!r} table; {who} needs a {' or '.join(map(repr, expected))} "
                         f"table ({how})")
    return t


def _place(own_pose, waypoint, obstacles, most: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The checked state of a vehicle among obstacles: own pose (3,), waypoint (2,) and obstacle
    centres (K, 2), 0 <= K <= most."""
    return (_arg.pose("own_pose", own_pose), _arg.point("waypoint", waypoint),
            _arg.rows("obstacles", obstacles, 2, "x, y", most))


# ---------------------------------------------------------------- chapter 7: intercept look-ahead

@njit(cache=True)
def _intercept_decide(own, reds, tab, cand, linear, T, H):  # pragma: no cover - compiled
    """One compiled call per decision: the simulator's relative states and look-ahead (7.48)
    (control/compiled.py) and, for the record, every red's (T_i, H_i) (7.49) at the chosen candidate
    into T, H (N,). Returns (candidate index, the red of least T_i, min_i T_i + sum_i H_i)."""
    rels = np.empty((reds.shape[0], 3))
    for i in range(reds.shape[0]):
        _compiled.relative(own, reds[i], rels[i])
    k = _compiled.lookahead(tab, rels, cand, linear)
    red, hsum = 0, 0.0
    for i in range(reds.shape[0]):
        t, h = _compiled.terms(tab, rels[i], cand[k:k + 1], linear)
        T[i], H[i] = t[0], h[0]
        hsum += h[0]
        if T[i] < T[red]:
            red = i
    return k, red, T[red] + hsum


@dataclass(frozen=True, eq=False)
class InterceptDecision:
    """One intercept decision: ``u`` (rad/s); ``index`` its position among the candidates (-1 for
    the one-on-one policy, whose u is a table control); ``red`` the targeted red, the one of least
    expected time T_i(u) (7.48); ``time`` (N,) T_i(u) (s) and ``hazard`` (N,) H_i(u) (7.49) of
    every red at the chosen u (the table's T and H for the one-on-one policy); ``cost`` the
    (7.48) cost min_i T_i + sum_i H_i of the chosen u."""

    u: float
    index: int
    red: int
    time: np.ndarray
    hazard: np.ndarray
    cost: float


@dataclass(frozen=True, eq=False)
class InterceptController:
    """Blue's controller among N reds on one group of a tail-chase table (section 7.5).

    ``policy="lookahead"``: the one-step look-ahead (7.48)-(7.49) over ``candidates``, the chain's
    one-step law of the table rebuilt for each candidate (finer turn rates than the table's are
    fine). ``policy="nearest"``: the one-on-one table control toward the red of least expected
    time (the baseline that ignores the others' hazards). Build with ``from_table``."""

    table: RoleTable
    candidates: np.ndarray
    policy: str = "lookahead"
    lookup: str = "nearest"
    _pack: tuple = field(default=(), repr=False, compare=False)

    def __post_init__(self) -> None:
        # the options are checked here, so a controller built without from_table is checked too
        u_max = max(abs(c) for c in self.table.role.model.controls)
        object.__setattr__(self, "candidates", _arg.rates("candidates", self.candidates, u_max, self.table.source))
        _arg.choice("policy", self.policy, ("lookahead", "nearest"))
        _arg.choice("lookup", self.lookup, LOOKUPS)
        if not self._pack:  # the compiled loops' form of the table, made once
            object.__setattr__(self, "_pack", _compiled.pack(self.table))

    @classmethod
    def from_table(cls, path: str | Path, group: str = "blue", candidates=SECTION_7_5_CANDIDATES,
                   policy: str = "lookahead", lookup: str = "nearest") -> InterceptController:
        """The controller on group ``group`` of the tail-chase table ``path`` (``blue``: with the
        avoidance set of Fig. 7.3; ``blue_plain``; ``red``); ``candidates`` in rad/s."""
        _problem("path", path, ("tailchase",), "InterceptController", "dubins-nav solve tailchase")
        tbl = load_role_table(path, _arg.text("group", group, "a group name: blue, blue_plain or red"))
        return cls(tbl, candidates, policy, lookup)

    @property
    def speed(self) -> float:
        """Blue's speed v (the table's, length unit per s)."""
        return self.table.role.model.v_self

    @staticmethod
    def _state(own_pose, red_poses) -> tuple[np.ndarray, np.ndarray]:
        """The checked own pose (3,) and reds (N, 3), 1 <= N <= MAX_REDS."""
        return (_arg.pose("own_pose", own_pose),
                _arg.rows("red_poses", red_poses, 3, "x, y, heading", _arg.MAX_REDS, least=1))

    def relative(self, own_pose, red_poses) -> np.ndarray:
        """(r, phi, alpha) (N, 3) of every red seen from blue (own_pose (3,), red_poses (N, 3))."""
        from ..kinematics import relative_state

        X, R = self._state(own_pose, red_poses)
        return relative_state(X[None], R)

    def __call__(self, own_pose, red_poses) -> InterceptDecision:
        """The decision for blue at ``own_pose`` (x, y, heading) among reds ``red_poses`` (N, 3)."""
        X, R = self._state(own_pose, red_poses)
        linear = self.lookup == "linear"
        if self.policy == "nearest":
            rel = self.relative(X, R)
            T, H = _lookahead.table_values(self.table, rel, self.lookup)
            red = int(np.argmin(T))
            u = float(_lookahead.table_control(self.table, rel[red:red + 1], self.lookup)[0])
            return InterceptDecision(u, -1, red, T, H, float(T.min() + H.sum()))
        T, H = np.empty(len(R)), np.empty(len(R))
        k, red, cost = _intercept_decide(X, R, self._pack, self.candidates, linear, T, H)
        return InterceptDecision(float(self.candidates[k]), k, red, T, H, cost)

    def event(self, own_pose, red_poses) -> tuple[str, int]:
        """("intercept", i) when blue is in red i's tail sector (7.14), ("collision", i) within
        the collision radius r_min of red i (7.15) (first), else ("", -1); exact sets."""
        rel = self.relative(own_pose, red_poses)
        s = self.table.role.sector
        hit = np.flatnonzero(rel[:, 0] <= s.collision)
        if len(hit):
            return "collision", int(hit[0])
        tail = np.flatnonzero(s.contains(rel[:, 0], rel[:, 1], rel[:, 2]))
        return ("intercept", int(tail[0])) if len(tail) else ("", -1)


# ---------------------------------------------------------------- chapters 5 and 8: obstacle navigation

@dataclass(frozen=True, eq=False)
class ObstacleDecision:
    """One composed decision: ``u`` (rad/s) and its ``index`` among the candidates; ``cost`` (U,)
    the composite cost of every candidate; ``feasible`` (U,) which met (8.39); ``fallback`` True
    when none did (then u is the most cautious candidate); ``r_w``, ``phi_w`` the waypoint seen
    from the vehicle and ``V_w`` the waypoint table's value there; ``obstacles`` (K,) the indices
    (into the caller's array) of the obstacles within the obstacle table's range, the ones the
    decision used, and ``V_o`` (K,) their table values."""

    u: float
    index: int
    cost: np.ndarray
    feasible: np.ndarray
    fallback: bool
    r_w: float
    phi_w: float
    V_w: float
    obstacles: np.ndarray
    V_o: np.ndarray


@dataclass(frozen=True, eq=False)
class ObstacleNavigator:
    """A vehicle to a waypoint among obstacles: one waypoint table, one obstacle table applied to
    every obstacle in its range (the composition of ``control.composition``).

    With a hazard obstacle table (5.24) this is chapter 5's (5.35)-(5.38); with a safe table (8.31)
    chapter 8's (8.37)-(8.41), with the constraint (8.39) when ``buffer`` (m) is given. Without an
    obstacle table: the waypoint table alone. Build with ``from_tables``."""

    waypoint: PlanarTable
    obstacle: PlanarTable | None
    candidates: np.ndarray
    form: str = "consistent"
    buffer: float | None = None

    def __post_init__(self) -> None:
        # the options are checked here, so a navigator built without from_tables is checked too
        object.__setattr__(self, "candidates", _arg.rates("candidates", self.candidates, self.waypoint.u_max,
                                                          self.waypoint.source))
        _arg.choice("form", self.form, _composition.FORMS)
        object.__setattr__(self, "buffer", _arg.optional_number("buffer", self.buffer, 0.0, open_lo=True,
                                                                what="a value bound m (8.39)"))

    @classmethod
    def from_tables(cls, waypoint_table: str | Path, obstacle_table: str | Path | None = None, candidates=None,
                    form: str = "consistent", obstacle_value: str = "value",
                    buffer: float | None = None) -> ObstacleNavigator:
        """The navigator on a waypoint table ((5.15) or (8.18)) and an obstacle table ((5.24)
        hazard or (8.31) safe; ``obstacle_value="hazard"`` uses V_o - T_o of a safe table, the time
        to safety counted once); ``candidates`` the turn rates searched (default the waypoint
        table's controls); ``form`` ``consistent`` or ``text`` (control/composition.py)."""
        _problem("waypoint_table", waypoint_table, ("waypoint",), "ObstacleNavigator's waypoint_table",
                 "dubins-nav solve waypoint")
        wp = load_planar_table(waypoint_table)
        obs = None
        if obstacle_table is not None:
            _problem("obstacle_table", obstacle_table, ("obstacle",), "ObstacleNavigator's obstacle_table",
                     "dubins-nav solve obstacle")
            obs = load_planar_table(obstacle_table, _arg.choice("obstacle_value", obstacle_value, ("value", "hazard")))
            if not math.isclose(wp.v, obs.v):
                raise TableError(f"{obstacle_table}: speed v = {obs.v:g}; expected the waypoint table's "
                                 f"v = {wp.v:g} ({waypoint_table})")
        return cls(wp, obs, wp.controls if candidates is None else candidates, form, buffer)

    @property
    def speed(self) -> float:
        """The vehicle's speed v (the tables', length unit per s)."""
        return self.waypoint.v

    @property
    def reach_radius(self) -> float:
        """Obstacles beyond this distance (m) contribute nothing: the obstacle table's range."""
        if self.obstacle is None:
            return 0.0
        ax = self.obstacle.grid.axes[0]
        return ax.hi + 0.5 * ax.step

    def __call__(self, own_pose, waypoint, obstacles=()) -> ObstacleDecision:
        """The decision at ``own_pose`` (x, y, heading) for the waypoint ``waypoint`` (x, y) and
        obstacle centres ``obstacles`` (K, 2) (K may be 0)."""
        X, W, O = _place(own_pose, waypoint, obstacles, _arg.MAX_OBSTACLES)
        r_w, phi_w = _tracking.relative(X, W)
        near = np.zeros(0, dtype=np.int64)
        rel_o = np.zeros((0, 2))
        if self.obstacle is not None and len(O):
            # one distance pass over all; bearings only for those in range
            near = np.flatnonzero(_composition.in_range(self.obstacle, np.hypot(O[:, 0] - X[0], O[:, 1] - X[1])))
            rel_o = np.column_stack(_tracking.relative(X, O[near]))
        dec, w, o = _composition.composed_control(self.candidates, self.waypoint, self.obstacle,
                                                  (float(r_w), float(phi_w)), rel_o, self.form, self.buffer)
        V_o = o.value if o is not None else np.zeros(0)
        return ObstacleDecision(dec.u, dec.index, dec.cost, dec.feasible, bool(dec.fallback), float(r_w),
                                float(phi_w), float(w.value[0]), near, V_o)

    def event(self, own_pose, waypoint, obstacles=()) -> str:
        """``collided`` within the obstacle table's radius d of an obstacle centre (8.11),
        ``reached`` within R_min of the waypoint (8.10), else "" (at this instant)."""
        X, W, O = _place(own_pose, waypoint, obstacles, _arg.MAX_OBSTACLES)
        if self.obstacle is not None and len(O) and np.hypot(*(O - X[:2]).T).min() <= self.obstacle.radius:
            return "collided"
        return "reached" if math.hypot(*(W - X[:2])) <= self.waypoint.radius else ""


# ---------------------------------------------------------------- chapter 9: team assignment

@dataclass(frozen=True, eq=False)
class TeamDecision:
    """One team step: ``u`` (N,) every blue's turn rate (rad/s); ``targets`` (N,) the red each blue
    flies to (index into the reds passed); ``assignment`` the assignment in force (pass it back
    next step); ``switched`` whether (9.27) switched now; ``T`` (N, M) the expected times (s)."""

    u: np.ndarray
    targets: np.ndarray
    assignment: _assignment.Assignment
    switched: bool
    T: np.ndarray


@dataclass(frozen=True, eq=False)
class TeamController:
    """N blues inspecting M reds on one inspection table (chapter 9, Fig. 9.5).

    Each call re-assigns (``control.assignment.reassign``): the min-max assignment (9.20) at the
    start (``current=None``) and after an inspection (``inspected=True``, the inspected red already
    left out of the reds passed); between inspections ``mode="sequential"`` keeps the assignment,
    ``"dynamic"`` switches by (9.27) with ``p`` and the threshold C_ (section 9.5). Each blue then
    flies the table's control toward its red. Build with ``from_table``."""

    table: RoleTable
    mode: str = "dynamic"
    p: float = 0.05
    threshold: float = 0.0
    threshold_on: str = "tau_s"
    lookup: str = "nearest"

    def __post_init__(self) -> None:
        # the options are checked here, so a controller built without from_table is checked too
        _arg.choice("mode", self.mode, ("sequential", "dynamic"))
        object.__setattr__(self, "p", _arg.number("p", self.p, 0.0, 1.0, open_lo=True, open_hi=True,
                                                  what="a fraction (9.27)"))
        object.__setattr__(self, "threshold", _arg.number("threshold", self.threshold, 0.0, what="seconds C_"))
        _arg.choice("threshold_on", self.threshold_on, ("tau_s", "reference"))
        _arg.choice("lookup", self.lookup, LOOKUPS)

    @classmethod
    def from_table(cls, path: str | Path, mode: str = "dynamic", p: float = 0.05, threshold: float | None = None,
                   threshold_on: str = "tau_s", lookup: str = "nearest") -> TeamController:
        """The controller on the inspection table ``path``; ``threshold`` C_ (s), default the
        table's smallest non-zero expected time (section 9.5)."""
        _problem("path", path, ("inspection",), "TeamController", "dubins-nav solve inspection")
        tbl = load_role_table(path, "/")
        thr = _assignment.switching_threshold(tbl.time) if threshold is None else threshold
        return cls(tbl, mode, p, thr, threshold_on, lookup)

    @property
    def speed(self) -> float:
        """The blues' speed v_B (the table's)."""
        return self.table.role.model.v_self

    def relative(self, blues, reds) -> np.ndarray:
        """(r, phi, alpha) (N, M, 3) of every red seen from every blue."""
        from ..kinematics import relative_state

        B = _arg.rows("blues", blues, 3, "x, y, heading", _arg.MAX_TEAM, least=1)
        R = _arg.rows("reds", reds, 3, "x, y, heading", _arg.MAX_TEAM, least=1)
        return relative_state(B[:, None, :], R[None, :, :])

    def __call__(self, blues, reds, current: _assignment.Assignment | None = None,
                 inspected: bool = False) -> TeamDecision:
        """The step for blues (N, 3) and the reds still to inspect (M, 3); ``current`` the
        previous decision's ``assignment`` (None at the start); ``inspected`` a red was inspected
        since (the sets changed: a fresh (9.20))."""
        rel = self.relative(blues, reds)
        n, m = rel.shape[:2]
        inspected = _arg.flag("inspected", inspected)
        _check_current(current, inspected, n, m)
        T = _lookahead.table_values(self.table, rel.reshape(-1, 3), self.lookup)[0].reshape(n, m)
        a, switched = _assignment.reassign(T, current, self.mode, self.p, self.threshold, inspected or current is None,
                                           threshold_on=self.threshold_on)
        targets = np.array([i for _, i in a.pairs], dtype=np.int64)
        u = _lookahead.table_control(self.table, rel[np.arange(n), targets], self.lookup)
        return TeamDecision(np.asarray(u, dtype=float), targets, a, bool(switched), T)

    def inspections(self, blues, reds) -> np.ndarray:
        """(N, M) True where blue j is in red i's tail sector (9.7): red i is inspected."""
        rel = self.relative(blues, reds)
        return np.asarray(self.table.role.sector.contains(rel[..., 0], rel[..., 1], rel[..., 2]), dtype=bool)


def _check_current(current, inspected: bool, n: int, m: int) -> None:
    """``current`` None or an Assignment; unless ``inspected`` (a fresh (9.20) ignores it) one
    that fits n blues and m reds under (9.22) with a cost >= 0 (s, inf allowed)."""
    if current is None:
        return
    if not isinstance(current, _assignment.Assignment):
        raise _arg.invalid("current", current, "None or the previous decision's assignment")
    if inspected:
        return
    try:
        fits = _assignment.is_feasible(current.pairs, n, m)
    except (TypeError, ValueError):  # pairs that are not (blue, red) index pairs
        fits = False
    if not fits:
        raise _arg.invalid("current", current.pairs, f"an assignment that fits {n} blues and {m} reds under "
                           "(9.22) (pass inspected=True when the reds or blues changed)")
    if not (isinstance(current.cost, numbers.Real) and current.cost >= 0):
        raise _arg.invalid("current", current, "an assignment whose cost is a time >= 0 (s)")


# ---------------------------------------------------------------- chapter 11: navigation search

# a search decision is the controller's own record: navigation.SearchDecision
SearchDecision = _navigation.SearchDecision


@dataclass(frozen=True, eq=False)
class SearchNavigator:
    """A vehicle to a waypoint among N obstacles on the one 4-D navigation table (chapter 11).

    ``controller``: ``bfs``, ``dfs``, ``bfsc`` (the multi-step search (11.58)-(11.63) up to
    ``n_max`` steps of ``step`` s), ``lookahead`` (one step) or ``max_hazard`` (11.56).
    ``on_failure``: what a failed search does, ``max_hazard`` (11.56) or ``planner`` (ask the
    planner of ``control.planner`` for help, keeping ``clearance`` m from every obstacle). ``actions``
    None: the table's controls; ``clearance`` None: the table's d plus one turn radius v / u_max.
    Build with ``from_table``."""

    table: _navigation.NavigationTable
    controller: str = "bfsc"
    n_max: int = 3
    actions: np.ndarray | None = None
    step: float = 0.1
    lookup: str = "linear"
    on_failure: str = "max_hazard"
    clearance: float | None = None
    _most_obstacles: int = field(default=0, init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        # the options are checked here, so a navigator built without from_table is checked too
        tbl, put = self.table, partial(object.__setattr__, self)
        controller = _arg.choice("controller", self.controller, _navigation.CONTROLLERS)
        put("actions", _arg.rates("actions", tbl.controls if self.actions is None else self.actions, tbl.u_max,
                                  tbl.source))
        n_max = _arg.integer("n_max", self.n_max, 1, 8, "a search depth")
        put("n_max", n_max)
        nodes = _navigation.search_nodes(controller, len(self.actions), n_max)
        if nodes > _arg.MAX_SEARCH_WORK:  # the tree grows as p^n_max: refuse before searching it
            raise _arg.invalid("n_max", self.n_max, f"a depth whose {controller} search of {len(self.actions)} "
                               f"actions has at most {_arg.MAX_SEARCH_WORK:.0e} nodes (this one has {nodes})")
        put("step", _arg.number("step", self.step, 0.0, open_lo=True, what="seconds"))
        _arg.choice("lookup", self.lookup, LOOKUPS)
        planner = _arg.choice("on_failure", self.on_failure, ("max_hazard", "planner")) == "planner"
        clearance = tbl.d + tbl.v / tbl.u_max if self.clearance is None else self.clearance
        put("clearance", _arg.number("clearance", clearance, tbl.d, open_lo=True,
                                     what=f"metres above the collision distance d = {tbl.d:g} of {tbl.source}"))
        # every node reads every obstacle (and a failed search may ask the planner): bound their product
        most = min(_arg.MAX_OBSTACLES, _arg.MAX_SEARCH_WORK // nodes)
        put("_most_obstacles", min(most, _arg.MAX_PLANNER_OBSTACLES) if planner else most)

    @classmethod
    def from_table(cls, path: str | Path, controller: str = "bfsc", n_max: int = 3, actions=None,
                   step: float = 0.1, lookup: str = "linear", on_failure: str = "max_hazard",
                   clearance: float | None = None) -> SearchNavigator:
        """The navigator on the navigation table ``path``; ``actions`` the turn rates searched
        (default the table's controls), ``step`` the decision step (s; section 11.5: 0.1);
        ``clearance`` the planner's (m, default the table's d plus one turn radius v / u_max)."""
        _problem("path", path, ("navigation",), "SearchNavigator", "dubins-nav solve navigation")
        tbl = _navigation.load_navigation_table(path, hazard=True)
        return cls(tbl, controller, n_max, actions, step, lookup, on_failure, clearance)

    @property
    def speed(self) -> float:
        """The vehicle's speed v (the table's)."""
        return self.table.v

    def __call__(self, own_pose, waypoint, obstacles=(), help=None) -> SearchDecision:
        """The decision at ``own_pose`` (x, y, heading) for the waypoint (x, y) and the obstacle
        centres (N, 2) (N may be 0); every obstacle is read from the table (no range cut). With
        ``on_failure="planner"`` pass the previous decision's ``help`` (None at the start)."""
        X, W, O = _place(own_pose, waypoint, obstacles, self._most_obstacles)
        _check_help(help)
        r_o, phi_o = _tracking.relative(X, O)
        if self.on_failure == "planner":
            return _navigation.guide(self.table, self.controller, X, W, O, r_o, phi_o, self.actions, self.step,
                                     self.n_max, self.lookup == "linear", self.clearance, help)
        r_w, phi_w = _tracking.relative(X, W)
        return _navigation.decide(self.table, self.controller, float(r_w), float(phi_w), r_o, phi_o, self.actions,
                                  self.step, self.n_max, self.lookup == "linear")

    def event(self, own_pose, waypoint, obstacles=()) -> str:
        """``collided`` within d of an obstacle centre, ``reached`` within R_min of the waypoint,
        else "" (at this instant)."""
        X, W, O = _place(own_pose, waypoint, obstacles, _arg.MAX_OBSTACLES)
        if len(O) and np.hypot(*(O - X[:2]).T).min() <= self.table.d:
            return "collided"
        return "reached" if math.hypot(*(W - X[:2])) <= self.table.r_min else ""


def _check_help(help) -> None:
    """``help`` None or the previous decision's ``Help`` at a finite corner (x, y)."""
    if help is None:
        return
    if not isinstance(help, _navigation.Help):
        raise _arg.invalid("help", help, "None or the previous decision's help")
    _arg.number("help.x", help.x)
    _arg.number("help.y", help.y)


# ---------------------------------------------------------------- chapter 10: shadow-avoiding tracking

BUILDING = "x, y, width, length, height[, yaw]"


def _buildings(buildings, h_min: float) -> list:
    """BuildingConfig records (m, rad) from ``buildings``, a non-empty list of rows (x, y, width,
    length, height[, yaw]) or BuildingConfigs, each finite, of positive size, its roof above h_min."""
    from ..geometry.buildings import BuildingConfig

    if not isinstance(buildings, (list, tuple, np.ndarray)):
        raise _arg.invalid("buildings", buildings, f"a list of ({BUILDING}) rows")
    _arg.count("buildings", buildings, _arg.MAX_BUILDINGS, "buildings")
    if len(buildings) == 0:
        raise _arg.invalid("buildings", buildings, "at least one building")
    out = []
    for k, b in enumerate(buildings):
        name = f"buildings[{k}]"
        if isinstance(b, BuildingConfig):
            row = (b.x, b.y, b.width, b.length, b.height, b.yaw)
        elif isinstance(b, (list, tuple, np.ndarray)) and len(b) in (5, 6):
            row = _arg.vector(name, b, len(b), BUILDING).tolist()
        else:
            raise _arg.invalid(name, b, f"({BUILDING})")
        x, y, width, length, height, yaw = (*row, 0.0) if len(row) == 5 else row
        out.append(BuildingConfig(_arg.number(f"{name}.x", x), _arg.number(f"{name}.y", y),
                                  _arg.number(f"{name}.width", width, 0.0, open_lo=True, what="metres"),
                                  _arg.number(f"{name}.length", length, 0.0, open_lo=True, what="metres"),
                                  _arg.number(f"{name}.height", height, h_min, open_lo=True,
                                              what=f"metres (a roof above h_min = {h_min:g})"),
                                  _arg.number(f"{name}.yaw", yaw, what="radians")))
    return out


@dataclass(frozen=True, eq=False)
class ShadowTrackerDecision:
    """One tracking decision: ``u`` (rad/s); ``mode`` ``orbit``, ``avoid`` or ``escape`` (which rule
    chose u); ``in_shadow`` whether the UAV is in a shadow now; ``V_max`` the largest obstacle
    value (10.26) (nan: none in range); ``obstacle`` its index in ``obstacles`` (-1);
    ``obstacles`` (K, 2) the shadow-describing obstacle centres of this step (Fig. 10.3c)."""

    u: float
    mode: str
    in_shadow: bool
    V_max: float
    obstacle: int
    obstacles: np.ndarray = field(repr=False)


@dataclass(frozen=True, eq=False)
class ShadowTracker:
    """A UAV at altitude ``altitude`` keeping a ground target in sight among buildings (chapter 10).

    Each call computes the buildings' shadows for the target's position (10.14)-(10.15), the
    obstacles along their edges, and flies the shadow-avoiding control (10.27) (``policy="avoid"``)
    or the orbit table alone (``"orbit"``, the baseline that ignores shadows); the escape pursuit
    (10.28) inside a shadow. Build with ``from_tables``."""

    avoid: _tracking.TrackingTable
    orbit: _tracking.TrackingTable
    points: np.ndarray
    altitude: float
    spacing: float | None = None
    reach: float = 200.0
    policy: str = "avoid"
    lookup: str = "nearest"

    def __post_init__(self) -> None:
        # the options are checked here, so a tracker built without from_tables is checked too;
        # spacing below D / 10 would only multiply the shadow obstacles (and the time of a call)
        put, D = partial(object.__setattr__, self), self.avoid.D
        put("altitude", _arg.number("altitude", self.altitude, 0.0, open_lo=True, what="metres"))
        put("spacing", _arg.number("spacing", 2.0 * D if self.spacing is None else self.spacing, 0.1 * D,
                                   what=f"metres, at least D / 10 of {self.avoid.source}"))
        put("reach", _arg.number("reach", self.reach, 0.0, open_lo=True, what="metres"))
        _arg.choice("policy", self.policy, ("avoid", "orbit"))
        _arg.choice("lookup", self.lookup, LOOKUPS)

    @classmethod
    def from_tables(cls, avoid_table: str | Path, orbit_table: str | Path, buildings, altitude: float = 80.0,
                    h_min: float = 10.0, spacing: float | None = None, reach: float = 200.0,
                    policy: str = "avoid", lookup: str = "nearest") -> ShadowTracker:
        """The tracker on the 4-D shadow table and the (r_T, phi_T) orbit table (``dubins-nav
        solve tracking``, ``table: shadow`` / ``orbit``); ``buildings`` rows (x, y, width,
        length, height[, yaw]) (m, rad) of boxes; ``spacing`` of the shadow obstacles (default
        2 D, one diameter); shadow obstacles beyond ``reach`` of the target are dropped."""
        from ..geometry.buildings import Building

        tabs = []
        for name, path, kind in (("avoid_table", avoid_table, "shadow"), ("orbit_table", orbit_table, "orbit")):
            _problem(name, path, ("tracking",), f"ShadowTracker's {name}",
                     f"dubins-nav solve tracking, table: {kind}")
            t = _tracking.load_tracking_table(path)
            if t.kind != kind:
                raise TableError(f"{path}: a tracking table of kind {t.kind!r}; ShadowTracker's {name} needs "
                                 f"kind {kind!r} (solve tracking with table: {kind})")
            tabs.append(t)
        avoid, orbit = tabs
        for name in ("v", "u_max", "d"):
            if not math.isclose(getattr(avoid, name), getattr(orbit, name)):
                raise TableError(f"{orbit_table}: {name} = {getattr(orbit, name):g}; expected the avoid table's "
                                 f"{getattr(avoid, name):g} ({avoid_table})")
        altitude = _arg.number("altitude", altitude, 0.0, open_lo=True, what="metres")
        h_min = _arg.number("h_min", h_min, 0.0, altitude, open_lo=True, open_hi=True,
                            what="metres below the altitude")
        blds = [Building.from_config(b) for b in _buildings(buildings, h_min)]
        pts = np.stack([b.points(altitude, h_min) for b in blds])
        return cls(avoid, orbit, pts, altitude, spacing, reach, policy, lookup)

    @property
    def speed(self) -> float:
        """The UAV's speed v (the tables')."""
        return self.avoid.v

    def shadows(self, target):
        """The buildings' shadows on the UAV's plane for the target at ``target`` (x, y)."""
        from ..geometry.shadows import compute_shadows

        return compute_shadows(self.points, _arg.point("target", target), self.altitude)

    def __call__(self, own_pose, target) -> ShadowTrackerDecision:
        """The decision at ``own_pose`` (x, y, heading) for the ground target at ``target`` (x, y)."""
        from ..geometry.shadows import shadow_obstacles

        X, T = _arg.pose("own_pose", own_pose), _arg.point("target", target)
        sh = self.shadows(T)
        inside = bool(sh.contains(X[None, :2])[0])
        if self.policy == "orbit":
            d = _tracking.orbit_control(self.orbit, X, T, self.lookup)
            return ShadowTrackerDecision(d.u, d.mode, inside, d.V_max, d.index, np.zeros((0, 2)))
        # the obstacles the table can see from the UAV, also when it has fallen far behind
        far = float(np.hypot(*(X[:2] - T))) + self.avoid.r_o_max
        obs = shadow_obstacles(sh, self.spacing, max(self.reach, far))
        d = _tracking.shadow_avoiding_control(self.avoid, self.orbit, X, T, obs, inside, self.lookup)
        return ShadowTrackerDecision(d.u, d.mode, inside, d.V_max, d.index, obs)
