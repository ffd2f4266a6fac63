# Fig. 10.5: one building, a stationary target beside it, the orbit (baseline) and the
# shadow-avoiding UAVs from the same start. Layout ours: a 30 x 30 m, 50 m tall building 30 m east
# of the target; the UAV starts 50 m south heading east (on the orbit).
scenario: urban
avoid_table: tables/ch10_tracking.h5     # the 4-D (r_T, phi_T, r_o, phi_o) table (10.24)
orbit_table: tables/ch10_orbit.h5        # the 2-D (r_T, phi_T) circumnavigation table
altitude: 80.0         # m, the UAV's plane h (Fig. 10.4)
h_min: 10.0            # m, building points below this are not used (section 10.3)
reach: 200.0           # m, shadow obstacles farther than this from the target are dropped
buildings:
  - {x: 35.0, y: 0.0, width: 30.0, length: 30.0, height: 50.0}
target: {start: [0.0, 0.0], sigma: 0.0}
uav:
  start: {x: 0.0, y: -50.0, heading: 0.0}
timing: {sample_time: 0.1, max_time: 60.0}
snapshots: [0.0, 12.0, 30.0, 60.0]
shadow_times: [0.0]
