# Chapter 10 (Fig. 10.4 and the base of 10.6, 10.7): a UAV at 80 m orbits a ground target that drives along streets
# among 11 buildings (our layout, like Fig. 10.4: streets along y = 0, +-90 and x = 0, 120 m).
# Tables: `make tables/ch10_tracking.h5 tables/ch10_orbit.h5` (configs/ch10_tracking.yaml).
scenario: urban
avoid_table: tables/ch10_tracking.h5     # the 4-D (r_T, phi_T, r_o, phi_o) table (10.24)
orbit_table: tables/ch10_orbit.h5        # the 2-D (r_T, phi_T) circumnavigation table
altitude: 80.0         # m, the UAV's plane h (Fig. 10.4)
h_min: 10.0            # m, building points below this are not used (section 10.3)
reach: 200.0           # m, shadow obstacles farther than this from the target are dropped
buildings:             # footprint centre, size (m), roof height (m)
  - {x: -60.0, y: 40.0, width: 50.0, length: 40.0, height: 60.0}
  - {x: 60.0, y: 40.0, width: 40.0, length: 40.0, height: 45.0}
  - {x: 180.0, y: 40.0, width: 50.0, length: 40.0, height: 70.0}
  - {x: -60.0, y: -45.0, width: 40.0, length: 50.0, height: 35.0}
  - {x: 60.0, y: -40.0, width: 50.0, length: 40.0, height: 55.0}
  - {x: 180.0, y: -45.0, width: 40.0, length: 50.0, height: 40.0}
  - {x: -180.0, y: 40.0, width: 40.0, length: 40.0, height: 50.0}
  - {x: -180.0, y: -40.0, width: 40.0, length: 40.0, height: 65.0}
  - {x: 60.0, y: 130.0, width: 50.0, length: 40.0, height: 40.0}
  - {x: -60.0, y: 130.0, width: 40.0, length: 40.0, height: 55.0}
  - {x: 60.0, y: -130.0, width: 40.0, length: 40.0, height: 60.0}
target:
  path: [[-200.0, 0.0], [0.0, 0.0], [0.0, 90.0], [120.0, 90.0], [120.0, -90.0], [0.0, -90.0]]
  speed: 4.5           # m/s along the path (about 158 s to its end)
uav:
  start: {x: -200.0, y: -50.0, heading: 0.0}
shadow_times: [0.0, 60.0]   # Fig. 10.4 (b), (c): the target at the path's start and near the centre
