"""Shadow geometry (10.14)-(10.15) against hand-computed cases."""

import numpy as np
import pytest

from dubins_nav.geometry import Building, BuildingConfig, compute_shadows, shadow_obstacles
from dubins_nav.geometry.shadows import project

H, H_MIN = 40.0, 10.0


def box(x0, x1, y0, y1, height):
    return Building.from_config(BuildingConfig(x=(x0 + x1) / 2, y=(y0 + y1) / 2, width=x1 - x0,
                                               length=y1 - y0, height=height))


def as_set(vertices):
    return {tuple(np.round(v, 9)) for v in vertices}


def polygon_area(v):
    x, y = v[:, 0], v[:, 1]
    return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def test_projection_10_15_scales_by_h_over_hk():
    # a point 20 m up at (30, 40) seen from (10, 0): s = (20, 40, 20), v = T + (40/20) s
    v = project(np.array([[30.0, 40.0, 20.0]]), (10.0, 0.0), 40.0)
    assert np.allclose(v, [[50.0, 80.0]])


def test_cube_and_point_target_give_the_hand_computed_trapezoid():
    # cube 20 m: footprint [20, 40] x [-10, 10], roof 20 m; target at the origin, plane at 40 m.
    # roof corners scale by 40/20 = 2, h_min corners by 40/10 = 4: images (40, +-20), (80, +-20)
    # of the roof, (80, +-40), (160, +-40) of the base; (80, +-20) falls inside the hexagon
    cube = box(20, 40, -10, 10, 20.0)
    s = compute_shadows([cube.points(H, H_MIN)], (0.0, 0.0), H)
    assert as_set(s.hulls[0]) == {(40.0, -20.0), (80.0, -40.0), (160.0, -40.0), (160.0, 40.0),
                                  (80.0, 40.0), (40.0, 20.0)}
    # a trapezoid over x in [40, 80] (2400 m^2) and a rectangle over [80, 160] (6400 m^2)
    assert polygon_area(s.hulls[0]) == pytest.approx(8800.0, rel=1e-12)
    pts = np.array([[100, 0], [30, 0], [100, 39], [100, 41], [161, 0], [40, 0]], dtype=float)
    assert s.contains(pts).tolist() == [True, False, True, False, False, True]


def test_edge_samples_add_no_hull_vertex():
    cube = box(20, 40, -10, 10, 20.0)
    plain = compute_shadows([cube.points(H, H_MIN)], (3.0, -7.0), H)
    sampled = compute_shadows([cube.points(H, H_MIN, edge_samples=5)], (3.0, -7.0), H)
    assert as_set(plain.hulls[0]) == as_set(sampled.hulls[0])


def test_target_inside_the_footprint_is_surrounded_by_its_shadow():
    # footprint [-10, 10]^2, roof 20 m: h_min corners scale by 4 -> the square [-40, 40]^2
    b = box(-10, 10, -10, 10, 20.0)
    s = compute_shadows([b.points(H, H_MIN)], (0.0, 0.0), H)
    assert as_set(s.hulls[0]) == {(-40.0, -40.0), (40.0, -40.0), (40.0, 40.0), (-40.0, 40.0)}
    assert s.contains(np.array([[0, 0], [39, 0], [0, -39.9], [41, 0]], dtype=float)).tolist() == [
        True, True, True, False]


def test_roof_above_the_plane_is_cut_at_the_plane():
    # a 100 m tower under a 40 m plane: its roof points do not hide the plane (the slab is
    # cut at 40 m, image factor 1), so the shadow starts at the footprint itself
    tower = box(20, 40, -10, 10, 100.0)
    s = compute_shadows([tower.points(H, H_MIN)], (0.0, 0.0), H)
    assert (20.0, -10.0) in as_set(s.hulls[0]) and (20.0, 10.0) in as_set(s.hulls[0])
    assert s.contains(np.array([[21.0, 0.0], [19.0, 0.0]])).tolist() == [True, False]


def test_obstacles_at_vertices_and_at_most_one_diameter_apart():
    cube = box(20, 40, -10, 10, 20.0)
    s = compute_shadows([cube.points(H, H_MIN)], (0.0, 0.0), H)
    obs = shadow_obstacles(s, spacing=10.0, reach=1000.0)
    # edges 44.7, 80, 80, 80, 44.7, 40 m -> 5 + 8 + 8 + 8 + 5 + 4 points
    assert len(obs) == 38
    assert as_set(s.hulls[0]) <= as_set(obs)
    gaps = np.hypot(*np.diff(np.vstack([obs, obs[:1]]), axis=0).T)
    assert gaps.max() <= 10.0 + 1e-9 and gaps.min() == pytest.approx(np.hypot(40, 20) / 5)
    # reach 100 m: only obstacles within 100 m of the target, the near vertices among them
    near = shadow_obstacles(s, spacing=10.0, reach=100.0)
    assert np.hypot(*near.T).max() <= 100.0 + 1e-9
    assert {(40.0, -20.0), (40.0, 20.0)} <= as_set(near)
    assert 0 < len(near) < 38


def test_overlapping_shadows_merge_and_obstacles_inside_a_shadow_are_dropped():
    # a second block of the same height further out along the x axis: its shadow starts at
    # x = 120 inside the cube's (|y| <= 40 there), so within reach 150 m every one of its
    # obstacles lies inside the cube's shadow and is dropped; the cube's stay as they were
    cube = box(20, 40, -10, 10, 20.0)
    block = box(60, 80, -5, 5, 20.0)
    both = compute_shadows([cube.points(H, H_MIN), block.points(H, H_MIN)], (0.0, 0.0), H)
    alone = compute_shadows([cube.points(H, H_MIN)], (0.0, 0.0), H)
    other = compute_shadows([block.points(H, H_MIN)], (0.0, 0.0), H)
    assert (120.0, -10.0) in as_set(both.hulls[1])
    assert len(shadow_obstacles(other, 10.0, 150.0)) > 0
    assert np.array_equal(shadow_obstacles(both, 10.0, 150.0), shadow_obstacles(alone, 10.0, 150.0))
    # side by side, both contribute: no obstacle in the interior of the union, each on a boundary
    side = box(20, 40, 15, 35, 20.0)
    s = compute_shadows([cube.points(H, H_MIN), side.points(H, H_MIN)], (0.0, 0.0), H)
    obs = shadow_obstacles(s, 10.0, 200.0)
    signed = s.signed(obs)
    assert not (signed < -1e-6).any(axis=1).any()
    assert np.abs(signed).min(axis=1).max() < 1e-6
    n_each = [len(shadow_obstacles(compute_shadows([b.points(H, H_MIN)], (0.0, 0.0), H), 10.0, 200.0))
              for b in (cube, side)]
    assert len(obs) < sum(n_each)


def test_stacked_and_listed_points_agree():
    bs = [box(20, 40, -10, 10, 20.0), box(-50, -30, 0, 30, 35.0)]
    stacked = np.stack([b.points(H, H_MIN) for b in bs])
    a = compute_shadows(stacked, (5.0, 5.0), H)
    b = compute_shadows([p for p in stacked], (5.0, 5.0), H)
    assert np.allclose(a.equations, b.equations)
