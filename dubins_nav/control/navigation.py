"""Chapter 11 controllers over N obstacles, each read from the one 4-D navigation table.

Every obstacle i gives the 4-D state x_i = (r_w, phi_w, r_o^i, phi_o^i) (11.17): the same waypoint
part, its own obstacle part, and (11.55) the same table for all. Controllers:

- ``max_hazard`` (11.56): the table's control at the obstacle of the largest hazard H(x_i);
- ``lookahead``: one step, the action minimising V_upper (11.57) of the predicted state;
- ``bfs``, ``dfs``, ``bfsc``: the multi-step search (11.58)-(11.63) up to ``n_max`` steps
  (Appendix E; kernels in ``control.search``).

The predicted state of a node is the chain's mean motion over one decision step (the drift of
(11.13)-(11.16) times the step; the obstacles' mean positions stay put). When no sequence within
n_max lowers V_upper the search *fails* (the text's "ask for help"): the decision says so and
carries the first action of the least V_upper found (``u_search``). The vehicle cannot stop, so
``decide`` flies the max-hazard control (11.56): the single-obstacle optimal control for the most
hazardous obstacle, which Theorem 1 makes safe for that obstacle (the least-V_upper action was
measured to fly straight into the wall of Fig. 11.4: every action raises V_upper there). ``guide``
answers the call for help instead: the UAV flies to the first corner of a planner's shortest path
round every obstacle (``control.planner``) until the way to the waypoint is clear.

``reference_decide`` is a plain-Python implementation of the same searches (queues, recursion and
``Grid.lookup``), slow and obviously correct; tests check the compiled ones against it.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from .. import lookup
from ..angles import wrap
from ..grid import Grid
from ..problems import navigation
from ..mca.model import LocalModel

SEARCHES = ("bfs", "dfs", "bfsc")
CONTROLLERS = ("max_hazard", "lookahead") + SEARCHES


@dataclass(frozen=True, eq=False)
class NavigationTable:
    """The arrays and model of a navigation table: ``value``, ``hazard``, ``control`` (float32,
    grid-shaped; hazard/control None unless loaded), speed v (m/s), u_max (rad/s), sigma_o, d, R_min,
    M and the chain's turn rates; v, sigma_o and the turn rates from ``local_model``, the problem's
    local model of the table's chain."""

    grid: Grid
    value: np.ndarray
    hazard: np.ndarray | None
    control: np.ndarray | None
    v: float
    u_max: float
    sigma_o: float
    d: float
    r_min: float
    penalty: float
    controls: tuple[float, ...]
    source: str = ""
    local_model: LocalModel | None = None

    @cached_property
    def axes_arrays(self):
        """(lo, step, n, periodic) of the 4 axes for the kernels (``lookup.axes_arrays``)."""
        return lookup.axes_arrays(self.grid)


def load_navigation_table(path: str | Path, hazard: bool = False) -> NavigationTable:
    """Open a navigation table (TableError if missing or another problem's); ``hazard`` also loads
    the hazard and control arrays (the max-hazard controller's)."""
    from ..problems import get
    from ..tables import Table, TableError

    t = Table(path, problem=navigation.NAME)
    a = t.attrs
    cfg = t.config  # the stored config, checked against the table when it was opened
    lm = get("navigation").local_model(cfg)  # the chain: speed, the obstacle's noise, the turn rates
    _, obstacle = lm.blocks
    value = t.array("value")
    if not np.all(np.isfinite(value)):
        raise TableError(f"{path}: value has non-finite cells; solve it again")
    H = t.array("hazard") if hazard else None
    C = t.array("control") if hazard else None
    return NavigationTable(t.grid, value, H, C, float(obstacle.v), float(a["u_max"]), float(obstacle.sigma),
                           float(a["d"]), float(a["r_min"]), float(a["penalty"]), tuple(float(x) for x in lm.controls),
                           str(path), lm)


_CACHE: dict[tuple[str, int, bool], NavigationTable] = {}


def cached_navigation_table(path: str | Path, hazard: bool = False) -> NavigationTable:
    """``load_navigation_table`` once per process and file version (Monte Carlo workers reuse it)."""
    p = Path(path)
    key = (str(p.resolve()), p.stat().st_mtime_ns if p.exists() else -1, hazard)
    if key not in _CACHE:
        _CACHE[key] = load_navigation_table(p, hazard)
    return _CACHE[key]


@dataclass(frozen=True)
class Help:
    """The planner's help in progress (``control.planner``): the corner flown to (x, y, m)."""

    x: float
    y: float


@dataclass(frozen=True)
class SearchDecision:
    """One decision: turn rate u (rad/s); depth of the accepted sequence (0 for the one-step and
    max-hazard controllers' no-search decisions); failed: no sequence within n_max lowered V_upper
    ("ask for help"; u is then the max-hazard control when the table has it); V_upper at the
    current state and of the chosen node; nodes evaluated; the max-hazard obstacle (-1: none);
    u_search: the search's own choice (on failure the first action of the least V_upper found);
    help: the planner's help in progress after this decision (``guide``; None: not helped)."""

    u: float
    depth: int
    failed: bool
    v_upper: float
    v_best: float
    nodes: int
    obstacle: int = -1
    u_search: float = math.nan
    help: Help | None = None


def decide(table: NavigationTable, controller: str, rw: float, pw: float, ro: np.ndarray, po: np.ndarray,
           actions: np.ndarray, ds: float, n_max: int, linear: bool = True) -> SearchDecision:
    """The controller's decision for the waypoint at (rw, pw) and obstacles at (ro, po) (N,) seen
    from the UAV (distances m, bearings rad, to the object from the heading); ``actions`` the turn
    rates searched, ``ds`` the decision step (s), ``n_max`` the search depth."""
    from . import search

    lo, step, n, periodic = table.axes_arrays
    ro = np.ascontiguousarray(ro, dtype=float)
    po = np.ascontiguousarray(po, dtype=float)
    if controller == "max_hazard":
        u, i = _max_hazard(table, lo, step, n, periodic, linear, rw, pw, ro, po)
        v0 = search.v_upper(table.value, lo, step, n, periodic, linear, rw, pw, ro, po)
        return SearchDecision(u, 0, False, v0, v0, 0, i, u)
    fn = {"lookahead": search.bfs, "bfs": search.bfs, "dfs": search.dfs, "bfsc": search.bfsc}[controller]
    depth_max = 1 if controller == "lookahead" else n_max
    acts = np.ascontiguousarray(actions, dtype=float)
    a, depth, failed, v0, best, nodes = fn(table.value, lo, step, n, periodic, linear, rw, pw, ro, po, acts,
                                           ds, table.v, table.sigma_o ** 2, depth_max)
    if controller == "lookahead":  # no acceptance test: the least V_upper one step ahead
        depth, failed = 0, False
    u, i = float(acts[a]), -1
    if failed and table.control is not None:
        u, i = _max_hazard(table, lo, step, n, periodic, linear, rw, pw, ro, po)
    return SearchDecision(u, int(depth), bool(failed), float(v0), float(best), int(nodes), i, float(acts[a]))


def _max_hazard(table, lo, step, n, periodic, linear, rw, pw, ro, po) -> tuple[float, int]:
    """(11.56): the table's control (nearest cell) at the obstacle of the largest hazard, and its index."""
    from . import search

    if table.hazard is None or table.control is None:
        raise ValueError("max_hazard needs the table loaded with hazard=True")
    i, _ = search.max_hazard(table.hazard, lo, step, n, periodic, linear, rw, pw, ro, po)
    return float(search.control_at(table.control, lo, step, n, periodic, rw, pw, ro, po, i)), int(i)


def guide(table: NavigationTable, controller: str, pose, W, O, ro: np.ndarray, po: np.ndarray, actions: np.ndarray,
          ds: float, n_max: int, linear: bool, clearance: float, help: Help | None) -> SearchDecision:
    """``decide`` with the planner's help (``search.on_failure: planner``) for the UAV at ``pose``
    (x, y, heading), the waypoint ``W`` (2,) and obstacles ``O`` (N, 2) at (ro, po) from the UAV.
    A failed search asks the planner for the shortest path keeping ``clearance`` (m) from every
    obstacle; while helped (``help`` not None) the UAV flies to the path's first corner
    (``planner.follow``) by the table's control for it with no obstacle in reach, until the
    straight line to the waypoint keeps the clearance. Pass the previous decision's ``help`` (None at the start). The compiled flight loop
    takes the same steps."""
    from . import planner, search

    x, y, th = (float(c) for c in pose)
    wx, wy = float(W[0]), float(W[1])
    Ox, Oy = np.ascontiguousarray(O[:, 0], dtype=float), np.ascontiguousarray(O[:, 1], dtype=float)
    if help is not None:
        gx, gy, on = planner.follow(x, y, help.x, help.y, wx, wy, Ox, Oy, clearance)
        help = Help(gx, gy) if on else None
    asked = None
    rw = float(np.hypot(wx - x, wy - y))
    pw = float(wrap(math.atan2(wy - y, wx - x) - th))
    if help is None:
        asked = decide(table, controller, rw, pw, ro, po, actions, ds, n_max, linear)
        if not asked.failed:
            return asked
        gx, gy, _, found = planner.shortest_path_corner(x, y, wx, wy, Ox, Oy, clearance)
        if not found or (gx == wx and gy == wy):
            return asked
        help = Help(gx, gy)
    lo, step, n, periodic = table.axes_arrays
    grw = float(np.hypot(help.x - x, help.y - y))
    gpw = float(wrap(math.atan2(help.y - y, help.x - x) - th))
    u = float(search.control_at(table.control, lo, step, n, periodic, grw, gpw, ro, po, -1))
    if asked is not None:  # the failed search that asked for help, flown the helped way
        return dataclasses.replace(asked, u=u, obstacle=-1, help=help)
    v0 = float(search.v_upper(table.value, lo, step, n, periodic, linear, rw, pw, ro, po))  # for the record
    return SearchDecision(u, 0, False, v0, math.nan, 0, -1, math.nan, help)


def tree_nodes(p: int, n_max: int) -> int:
    """(.7): nodes of the full search tree, p + p^2 + ... + p^n_max (39 for 3 and 3, 3905 for 5 and 5)."""
    return sum(p ** j for j in range(1, n_max + 1))


def search_nodes(controller: str, p: int, n_max: int) -> int:
    """The most nodes one decision of ``controller`` evaluates with ``p`` actions to depth ``n_max``:
    the full tree for ``bfs`` and ``dfs``, p n_max constant sequences for ``bfsc``, p for
    ``lookahead``, 1 (the current state) for ``max_hazard``. Each node reads every obstacle."""
    if controller in ("bfs", "dfs"):
        return tree_nodes(p, n_max)
    return {"bfsc": p * n_max, "lookahead": p}.get(controller, 1)


# ---------------------------------------------------------------- plain-Python reference

@dataclass(frozen=True)
class _State:
    rw: float
    pw: float
    ro: np.ndarray
    po: np.ndarray


def reference_predict(s: _State, u: float, ds: float, v: float, sigma_o: float) -> _State:
    """The chain's mean motion over ds under u, per (11.13)-(11.16) (numpy)."""
    rw = max(s.rw + ds * (-v * math.cos(s.pw)), 1e-9)
    pw = float(wrap(s.pw + ds * (v * math.sin(s.pw) / s.rw - u)))
    ro = np.maximum(s.ro + ds * (-v * np.cos(s.po) + 0.5 * sigma_o ** 2 / s.ro), 1e-9)
    po = wrap(s.po + ds * (v * np.sin(s.po) / s.ro - u))
    return _State(rw, pw, ro, po)


def reference_v_upper(table: NavigationTable, s: _State, method: str) -> float:
    """(11.57) by ``Grid.lookup``."""
    if len(s.ro) == 0:
        pts = np.array([[s.rw, s.pw, table.grid.axes[2].hi, -math.pi]])
    else:
        pts = np.column_stack([np.full(len(s.ro), s.rw), np.full(len(s.ro), s.pw), s.ro, s.po])
    return float(np.max(table.grid.lookup(table.value, pts, method)))


def reference_decide(table: NavigationTable, controller: str, rw, pw, ro, po, actions, ds: float,
                     n_max: int, linear: bool = True) -> SearchDecision:
    """The searches of ``decide`` written plainly: BFS with a queue level by level, DFS by
    recursion, BFSC by predicting each constant sequence from the root (no failure fallback:
    compare ``u_search``)."""
    method = "linear" if linear else "nearest"
    root = _State(float(rw), float(pw), np.asarray(ro, dtype=float), np.asarray(po, dtype=float))
    acts = [float(a) for a in actions]
    score = lambda s: reference_v_upper(table, s, method)  # noqa: E731
    step = lambda s, u: reference_predict(s, u, ds, table.v, table.sigma_o)  # noqa: E731
    v0 = score(root)
    best = [math.inf, 0]  # least V_upper seen and its first action (the failure fallback)
    nodes = [0]

    def seen(val, first):
        nodes[0] += 1
        if val < best[0]:
            best[0], best[1] = val, first

    if controller in ("bfs", "lookahead"):
        depth_max = 1 if controller == "lookahead" else n_max
        level = deque([(root, [])])
        for depth in range(1, depth_max + 1):
            nxt = deque()
            while level:
                s, seq = level.popleft()
                for a in range(len(acts)):
                    nxt.append((step(s, acts[a]), seq + [a]))
            scored = [(score(s), seq) for s, seq in nxt]
            for val, seq in scored:
                seen(val, seq[0])
            val, seq = min(scored, key=lambda t: t[0])  # first of the least (stable)
            if val < v0:
                if controller == "lookahead":
                    return SearchDecision(acts[seq[0]], 0, False, v0, val, nodes[0], -1, acts[seq[0]])
                return SearchDecision(acts[seq[0]], depth, False, v0, val, nodes[0], -1, acts[seq[0]])
            level = nxt
        if controller == "lookahead":
            return SearchDecision(acts[best[1]], 0, False, v0, best[0], nodes[0], -1, acts[best[1]])
        return SearchDecision(acts[best[1]], depth_max, True, v0, best[0], nodes[0], -1, acts[best[1]])
    if controller == "dfs":
        def visit(s, seq):
            for a in range(len(acts)):
                child, cseq = step(s, acts[a]), seq + [a]
                val = score(child)
                seen(val, cseq[0])
                if val < v0:
                    return val, cseq
                if len(cseq) < n_max:
                    found = visit(child, cseq)
                    if found is not None:
                        return found
            return None

        found = visit(root, [])
        if found is not None:
            return SearchDecision(acts[found[1][0]], len(found[1]), False, v0, found[0], nodes[0], -1, acts[found[1][0]])
        return SearchDecision(acts[best[1]], n_max, True, v0, best[0], nodes[0], -1, acts[best[1]])
    if controller == "bfsc":
        for depth in range(1, n_max + 1):
            vals = []
            for a in range(len(acts)):
                s = root
                for _ in range(depth):
                    s = step(s, acts[a])
                vals.append(score(s))
                seen(vals[-1], a)
            a = int(np.argmin(vals))
            if vals[a] < v0:
                return SearchDecision(acts[a], depth, False, v0, vals[a], nodes[0], -1, acts[a])
        return SearchDecision(acts[best[1]], n_max, True, v0, best[0], nodes[0], -1, acts[best[1]])
    raise ValueError(f"controller must be one of {CONTROLLERS}, not {controller!r}")
