"""Chapter 10's controllers (10.25)-(10.28)."""

import math

import numpy as np

from dubins_nav.control.tracking import (cached_tracking_table, escape_control, orbit_control,
                                         shadow_avoiding_control)
from dubins_nav.geometry import Building, BuildingConfig, compute_shadows, shadow_obstacles
from dubins_nav.kinematics import arc_step


def test_escape_turns_towards_the_target():
    assert escape_control(0.5, 0.3) == 0.3 and escape_control(-0.5, 0.3) == -0.3
    assert escape_control(-math.pi, 0.3) == -0.3 and escape_control(0.0, 0.3) == 0.0


def test_controller_escapes_a_shadow_it_starts_in(tracking_tables):
    # the cube of the shadow tests: target at the origin, shadow x in [40, 160] at 40 m altitude.
    # The UAV starts deep inside it heading away from the target: (10.27) flies the escape
    # (10.28), turns back and leaves the shadow sooner than flying on (6 s to x = 160), then
    # flies the tables' controls again
    avoid, orbit = (cached_tracking_table(p) for p in tracking_tables)
    cube = Building.from_config(BuildingConfig(x=30.0, y=0.0, width=20.0, length=20.0, height=20.0))
    target = np.zeros(2)
    s = compute_shadows([cube.points(40.0, 10.0)], target, 40.0)
    obs = shadow_obstacles(s, 10.0, 200.0)
    X = np.array([60.0, 0.0, 0.0])
    modes, inside = [], []
    for _ in range(200):  # 20 s at 0.1 s
        shadowed = bool(s.contains(X[:2]))
        inside.append(shadowed)
        dec = shadow_avoiding_control(avoid, orbit, X, target, obs, shadowed)
        modes.append(dec.mode)
        X = np.array(arc_step(X[0], X[1], X[2], avoid.v, dec.u, 0.1), dtype=float)
    exit_step = inside.index(False)
    assert inside[0] and exit_step < 80
    assert set(modes[:exit_step]) == {"escape"}
    assert "avoid" in modes[exit_step:]
    assert not any(inside[exit_step:])


def test_far_from_every_obstacle_the_orbit_table_flies(tracking_tables):
    avoid, orbit = (cached_tracking_table(p) for p in tracking_tables)
    X = np.array([0.0, -50.0, 0.0])
    far = np.array([[1000.0, 1000.0]])
    d1 = shadow_avoiding_control(avoid, orbit, X, np.zeros(2), far, False)
    d2 = orbit_control(orbit, X, np.zeros(2))
    assert d1.mode == "orbit" and d1.u == d2.u


def test_the_obstacle_of_largest_value_decides(tracking_tables):
    avoid, orbit = (cached_tracking_table(p) for p in tracking_tables)
    X = np.array([0.0, -50.0, 0.0])
    obstacles = np.array([[40.0, -50.0], [12.0, -45.0], [-30.0, -50.0]])
    dec = shadow_avoiding_control(avoid, orbit, X, np.zeros(2), obstacles, False)
    one = [shadow_avoiding_control(avoid, orbit, X, np.zeros(2), obstacles[i:i + 1], False) for i in range(3)]
    k = int(np.argmax([o.V_max for o in one]))
    assert dec.index == k and dec.u == one[k].u and dec.V_max == max(o.V_max for o in one)
    # within D of an obstacle the value is M: escape
    close = shadow_avoiding_control(avoid, orbit, X, np.zeros(2), np.array([[2.0, -50.0]]), False)
    assert close.mode == "escape" and close.V_max == avoid.penalty
