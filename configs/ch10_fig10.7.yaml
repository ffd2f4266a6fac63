# Fig. 10.7: percent of time in shadow for N_B = 1..8 buildings drawn at random from the 11 of
# configs/ch10_urban.yaml (the same list: tests/test_urban.py checks it), a random UAV start at 10 to
# 90 m from the target's start (uniform over the annulus, uniform heading), the fixed street path;
# both controllers fly every run from the same start among the same buildings.
# Run k has N_B = count[k % 8]: `--runs 400` gives the text's 50 runs per N_B.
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
count: [1, 2, 3, 4, 5, 6, 7, 8]
target:
  path: [[-200.0, 0.0], [0.0, 0.0], [0.0, 90.0], [120.0, 90.0], [120.0, -90.0], [0.0, -90.0]]
  speed: 4.5           # m/s along the path (about 158 s to its end)
uav:
  random: {r: [10.0, 90.0]}
