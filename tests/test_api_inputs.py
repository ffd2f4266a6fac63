"""Every argument of the public controllers (dubins_nav.control) is checked at the boundary: NaN,
inf, a wrong length, a wrong type, too many items and an option out of range raise ValueError
(TableError for a table) whose message starts with the argument's name, before anything is
computed. Each case is one call on a controller built once from the tiny tables of conftest.py."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

NAN, INF = math.nan, math.inf
POSE, REDS, WAYPOINT = (0.0, 0.0, 0.0), [(0.8, 0.4, 0.5), (-0.5, 0.9, -1.0)], (1.0, 0.5)
OBSTACLES = [(0.6, 0.2), (-0.4, 0.7)]
BUILDING = (30.0, 0.0, 20.0, 20.0, 60.0)


@pytest.fixture(scope="module")
def navigation_table(nav_table):
    """The demo navigation table the session shares (conftest)."""
    return nav_table[2]


@pytest.fixture(scope="module")
def built(tiny_tables, tracking_tables, navigation_table):
    """{name: controller} of every controller, built once with good arguments."""
    from dubins_nav.control import (InterceptController, ObstacleNavigator, SearchNavigator, ShadowTracker,
                                    TeamController)

    return {"intercept": InterceptController.from_table(tiny_tables["tailchase"]),
            "obstacle": ObstacleNavigator.from_tables(tiny_tables["waypoint"], tiny_tables["obstacle"]),
            "team": TeamController.from_table(tiny_tables["inspection"]),
            "search": SearchNavigator.from_table(navigation_table, "bfs"),
            "planner": SearchNavigator.from_table(navigation_table, on_failure="planner"),
            "tracker": ShadowTracker.from_tables(*tracking_tables, [BUILDING]),
            "paths": {**tiny_tables, "navigation": navigation_table, "shadow": tracking_tables[0],
                      "orbit": tracking_tables[1]}}


def _help(x, y):
    from dubins_nav.control.navigation import Help

    return Help(x, y)


def _assignment(pairs, cost):
    from dubins_nav.control.assignment import Assignment

    return Assignment(pairs, cost, cost)


def _replace(name, **bad):
    """A call rebuilding controller ``name`` with one field changed (the dataclass constructor)."""
    return lambda c: dataclasses.replace(c[name], **bad)


# (controller, bad-argument class, the call on the built controllers, the argument named, text in the message)
CALLS = [
    # InterceptController: own_pose, red_poses
    ("intercept", "nan", lambda c: c["intercept"]((0, 0, NAN), REDS), "own_pose", "finite"),
    ("intercept", "inf", lambda c: c["intercept"](POSE, [(0.8, INF, 0.5)]), "red_poses", "finite"),
    ("intercept", "length", lambda c: c["intercept"]((0, 0), REDS), "own_pose", "shape (3,)"),
    ("intercept", "length", lambda c: c["intercept"](POSE, [(0.8, 0.4)]), "red_poses", "shape (N, 3)"),
    ("intercept", "length", lambda c: c["intercept"](POSE, []), "red_poses", "at least 1"),
    ("intercept", "type", lambda c: c["intercept"]("abc", REDS), "own_pose", "numbers"),
    ("intercept", "type", lambda c: c["intercept"](None, REDS), "own_pose", "numbers"),
    ("intercept", "type", lambda c: c["intercept"](POSE, {"red": (1, 1, 0)}), "red_poses", "rows"),
    ("intercept", "type", lambda c: c["intercept"](POSE, [(1, 1, 0), (1, 1)]), "red_poses", "rows"),
    ("intercept", "type", lambda c: c["intercept"].event(POSE, ["x", "y", "z"]), "red_poses", "rows"),
    ("intercept", "count", lambda c: c["intercept"](POSE, np.zeros((10 ** 6, 3))), "red_poses", "at most 1000"),
    # ObstacleNavigator: own_pose, waypoint, obstacles
    ("obstacle", "nan", lambda c: c["obstacle"](POSE, (NAN, 1.0), OBSTACLES), "waypoint", "finite"),
    ("obstacle", "inf", lambda c: c["obstacle"](POSE, WAYPOINT, [(INF, 0.0)]), "obstacles", "finite"),
    ("obstacle", "inf", lambda c: c["obstacle"].event((INF, 0, 0), WAYPOINT), "own_pose", "finite"),
    ("obstacle", "length", lambda c: c["obstacle"](POSE, (1, 1, 0), OBSTACLES), "waypoint", "shape (2,)"),
    ("obstacle", "length", lambda c: c["obstacle"](POSE, WAYPOINT, np.zeros((3, 3))), "obstacles", "(N, 2)"),
    ("obstacle", "type", lambda c: c["obstacle"](POSE, "ab", OBSTACLES), "waypoint", "numbers"),
    ("obstacle", "type", lambda c: c["obstacle"](POSE, WAYPOINT, None), "obstacles", "rows"),
    ("obstacle", "count", lambda c: c["obstacle"](POSE, WAYPOINT, np.zeros((10 ** 6, 2))), "obstacles",
     "at most 10000"),
    # TeamController: blues, reds, current, inspected
    ("team", "nan", lambda c: c["team"]([(0, 0, NAN)], REDS), "blues", "finite"),
    ("team", "inf", lambda c: c["team"]([POSE], [(INF, 0, 0)]), "reds", "finite"),
    ("team", "length", lambda c: c["team"]([(0, 0)], REDS), "blues", "(N, 3)"),
    ("team", "length", lambda c: c["team"]([POSE], []), "reds", "at least 1"),
    ("team", "type", lambda c: c["team"]([POSE], REDS, current="A1"), "current", "assignment"),
    ("team", "type", lambda c: c["team"]([POSE], REDS, inspected="yes"), "inspected", "True or False"),
    ("team", "type", lambda c: c["team"].inspections(None, REDS), "blues", "rows"),
    ("team", "range", lambda c: c["team"]([POSE], REDS, current=_assignment(((0, 5),), 1.0)), "current",
     "fits 1 blues and 2 reds"),
    ("team", "nan", lambda c: c["team"]([POSE], REDS, current=_assignment(((0, 0),), NAN)), "current", "cost"),
    ("team", "count", lambda c: c["team"](np.zeros((101, 3)), REDS), "blues", "at most 100"),
    # SearchNavigator: own_pose, waypoint, obstacles, help
    ("search", "inf", lambda c: c["search"]((0, 0, INF), WAYPOINT, OBSTACLES), "own_pose", "finite"),
    ("search", "nan", lambda c: c["search"](POSE, (0.0, NAN), OBSTACLES), "waypoint", "finite"),
    ("search", "length", lambda c: c["search"](POSE, WAYPOINT, [(1, 2, 3, 4)]), "obstacles", "(N, 2)"),
    ("search", "type", lambda c: c["search"](POSE, {"x": 1, "y": 2}, OBSTACLES), "waypoint", "numbers"),
    ("search", "type", lambda c: c["planner"](POSE, WAYPOINT, OBSTACLES, help="left"), "help", "help"),
    ("search", "nan", lambda c: c["planner"](POSE, WAYPOINT, OBSTACLES, help=_help(NAN, 0.0)), "help.x",
     "a number"),
    ("search", "count", lambda c: c["search"](POSE, WAYPOINT, np.zeros((10 ** 6, 2))), "obstacles",
     "at most 10000"),
    ("search", "count", lambda c: c["planner"](POSE, WAYPOINT, np.ones((201, 2))), "obstacles", "at most 200"),
    # ShadowTracker: own_pose, target
    ("tracker", "nan", lambda c: c["tracker"]((NAN, 0, 0), (0, 0)), "own_pose", "finite"),
    ("tracker", "inf", lambda c: c["tracker"](POSE, (0, -INF)), "target", "finite"),
    ("tracker", "length", lambda c: c["tracker"](POSE, (0, 0, 0)), "target", "shape (2,)"),
    ("tracker", "type", lambda c: c["tracker"](POSE, "ab"), "target", "numbers"),
    ("tracker", "type", lambda c: c["tracker"].shadows(None), "target", "numbers"),
]

OPTIONS = [
    # InterceptController.from_table and its dataclass
    ("intercept", "nan", lambda c: _from("intercept", c, candidates=[0.1, NAN]), "candidates", "finite"),
    ("intercept", "range", lambda c: _from("intercept", c, candidates=[0.9]), "candidates", "u_max"),
    ("intercept", "type", lambda c: _from("intercept", c, candidates="fast"), "candidates", "turn rates"),
    ("intercept", "type", lambda c: _from("intercept", c, group=5), "group", "group name"),
    ("intercept", "type", lambda c: _from("intercept", c, policy=None), "policy", "one of lookahead, nearest"),
    ("intercept", "type", lambda c: _replace("intercept", lookup="cubic")(c), "lookup", "one of nearest, linear"),
    ("intercept", "count", lambda c: _from("intercept", c, candidates=np.zeros(10 ** 6)), "candidates",
     "at most 1000"),
    ("intercept", "type", lambda c: _from("intercept", c, path=None), "path", "path"),
    # ObstacleNavigator.from_tables
    ("obstacle", "inf", lambda c: _from("obstacle", c, buffer=INF), "buffer", "or None"),
    ("obstacle", "nan", lambda c: _from("obstacle", c, buffer=NAN), "buffer", "or None"),
    ("obstacle", "range", lambda c: _from("obstacle", c, buffer=-1.0), "buffer", "(0, "),
    ("obstacle", "type", lambda c: _from("obstacle", c, buffer="1000"), "buffer", "or None"),
    ("obstacle", "type", lambda c: _replace("obstacle", buffer=True)(c), "buffer", "or None"),
    ("obstacle", "type", lambda c: _from("obstacle", c, form="printed"), "form", "one of"),
    ("obstacle", "type", lambda c: _from("obstacle", c, obstacle_value=1), "obstacle_value", "one of"),
    ("obstacle", "inf", lambda c: _from("obstacle", c, candidates=[INF]), "candidates", "finite"),
    ("obstacle", "type", lambda c: _from("obstacle", c, waypoint_table={"file": "w.h5"}), "waypoint_table", "path"),
    # TeamController.from_table
    ("team", "nan", lambda c: _from("team", c, p=NAN), "p", "(0, 1)"),
    ("team", "range", lambda c: _from("team", c, p=1.5), "p", "(0, 1)"),
    ("team", "type", lambda c: _from("team", c, p="0.05"), "p", "(0, 1)"),
    ("team", "inf", lambda c: _from("team", c, threshold=INF), "threshold", "seconds"),
    ("team", "range", lambda c: _from("team", c, threshold=-1.0), "threshold", "seconds"),
    ("team", "type", lambda c: _from("team", c, mode="greedy"), "mode", "one of sequential, dynamic"),
    ("team", "type", lambda c: _replace("team", threshold_on=None)(c), "threshold_on", "one of"),
    # SearchNavigator.from_table
    ("search", "range", lambda c: _from("search", c, n_max=0), "n_max", "1 .. 8"),
    ("search", "range", lambda c: _from("search", c, n_max=9), "n_max", "1 .. 8"),
    ("search", "type", lambda c: _from("search", c, n_max=3.0), "n_max", "1 .. 8"),
    ("search", "type", lambda c: _from("search", c, n_max=True), "n_max", "1 .. 8"),
    ("search", "count", lambda c: _from("search", c, controller="bfs", n_max=8,
                                        actions=np.linspace(-1, 1, 11)), "n_max", "at most 1e+07 nodes"),
    ("search", "nan", lambda c: _from("search", c, step=NAN), "step", "seconds"),
    ("search", "inf", lambda c: _from("search", c, step=INF), "step", "seconds"),
    ("search", "range", lambda c: _from("search", c, step=0.0), "step", "seconds"),
    ("search", "inf", lambda c: _from("search", c, clearance=INF), "clearance", "collision distance"),
    ("search", "range", lambda c: _from("search", c, clearance=0.05), "clearance", "collision distance"),
    ("search", "nan", lambda c: _from("search", c, actions=[NAN]), "actions", "finite"),
    ("search", "type", lambda c: _from("search", c, controller="astar"), "controller", "one of"),
    ("search", "type", lambda c: _replace("search", on_failure="pray")(c), "on_failure", "one of"),
    # ShadowTracker.from_tables
    ("tracker", "nan", lambda c: _from("tracker", c, altitude=NAN), "altitude", "metres"),
    ("tracker", "inf", lambda c: _from("tracker", c, reach=INF), "reach", "metres"),
    ("tracker", "range", lambda c: _from("tracker", c, h_min=100.0), "h_min", "below the altitude"),
    ("tracker", "range", lambda c: _from("tracker", c, spacing=0.01), "spacing", "D / 10"),
    ("tracker", "range", lambda c: _replace("tracker", reach=0.0)(c), "reach", "metres"),
    ("tracker", "type", lambda c: _from("tracker", c, spacing="2D"), "spacing", "metres"),
    ("tracker", "type", lambda c: _from("tracker", c, buildings=None), "buildings", "rows"),
    ("tracker", "type", lambda c: _from("tracker", c, buildings="abcde"), "buildings", "rows"),
    ("tracker", "length", lambda c: _from("tracker", c, buildings=[]), "buildings", "at least one"),
    ("tracker", "length", lambda c: _from("tracker", c, buildings=[(30, 0, 20, 20)]), "buildings[0]", "yaw"),
    ("tracker", "nan", lambda c: _from("tracker", c, buildings=[BUILDING, (30, 0, 20, NAN, 60)]), "buildings[1]",
     "finite"),
    ("tracker", "range", lambda c: _from("tracker", c, buildings=[(30, 0, -20, 20, 60)]), "buildings[0].width",
     "(0, "),
    ("tracker", "range", lambda c: _from("tracker", c, buildings=[(30, 0, 20, 20, 5)]), "buildings[0].height",
     "above h_min = 10"),
    ("tracker", "count", lambda c: _from("tracker", c, buildings=[BUILDING] * 1001), "buildings", "at most 1000"),
    ("tracker", "type", lambda c: _from("tracker", c, policy="ignore"), "policy", "one of avoid, orbit"),
]


def _from(name, c, **bad):
    """``from_table(s)`` of controller ``name`` on the fixture tables with one argument changed."""
    from dubins_nav.control import (InterceptController, ObstacleNavigator, SearchNavigator, ShadowTracker,
                                    TeamController)

    p = c["paths"]
    make, args = {"intercept": (InterceptController.from_table, {"path": p["tailchase"]}),
                  "obstacle": (ObstacleNavigator.from_tables, {"waypoint_table": p["waypoint"],
                                                               "obstacle_table": p["obstacle"]}),
                  "team": (TeamController.from_table, {"path": p["inspection"]}),
                  "search": (SearchNavigator.from_table, {"path": p["navigation"]}),
                  "tracker": (ShadowTracker.from_tables, {"avoid_table": p["shadow"], "orbit_table": p["orbit"],
                                                          "buildings": [BUILDING]})}[name]
    return make(**{**args, **bad})


def _ids(cases):
    return [f"{ctl}-{kind}-{arg}-{k}" for k, (ctl, kind, _, arg, _) in enumerate(cases)]


@pytest.mark.parametrize("controller, kind, call, argument, text", CALLS, ids=_ids(CALLS))
def test_a_bad_state_raises_valueerror_naming_the_argument(built, controller, kind, call, argument, text):
    with pytest.raises(ValueError) as exc:
        call(built)
    msg = str(exc.value)
    assert msg.startswith(f"{argument}: expected ") and text in msg, msg
    assert "\n" not in msg and len(msg) < 300, msg


@pytest.mark.parametrize("controller, kind, call, argument, text", OPTIONS, ids=_ids(OPTIONS))
def test_a_bad_option_raises_valueerror_naming_the_argument(built, controller, kind, call, argument, text):
    with pytest.raises(ValueError) as exc:
        call(built)
    msg = str(exc.value)
    assert msg.startswith(f"{argument}: expected ") and text in msg, msg
    assert "\n" not in msg and len(msg) < 300, msg


def test_every_controller_and_every_bad_argument_class_is_covered(built):
    from dubins_nav.control import __all__ as exported

    controllers = {n for n in exported if n.endswith(("Controller", "Navigator", "Tracker"))}
    assert controllers == {type(built[k]).__name__ for k in ("intercept", "obstacle", "team", "search", "tracker")}
    for name in ("intercept", "obstacle", "team", "search", "tracker"):
        kinds = {kind for ctl, kind, *_ in CALLS + OPTIONS if ctl == name}
        assert kinds >= {"nan", "inf", "type", "count"} and kinds & {"length", "range"}, (name, kinds)


def test_good_arguments_of_other_types_still_decide(built):
    """numpy arrays, tuples, lists and ints are all fine: the checks refuse only what is wrong."""
    d1 = built["intercept"](np.zeros(3), np.array(REDS))
    d2 = built["intercept"]([0, 0, 0], [list(r) for r in REDS])
    assert (d1.u, d1.red) == (d2.u, d2.red)
    assert built["obstacle"](POSE, np.array(WAYPOINT), np.zeros((0, 2))).u == built["obstacle"](POSE, WAYPOINT).u
    assert built["search"](POSE, WAYPOINT, []).nodes >= 1
    assert built["team"]([POSE], REDS, None, np.bool_(False)).targets.shape == (1,)
    assert _from("search", built, n_max=np.int64(2), step=1).n_max == 2


def test_a_table_path_that_is_no_table_is_a_tableerror(built, tmp_path):
    from dubins_nav.control import InterceptController, TableError

    with pytest.raises(TableError, match="no such table file"):
        InterceptController.from_table(tmp_path / "missing.h5")
