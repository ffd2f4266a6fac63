# Chapter 8, Fig. 8.4: six Brownian obstacles between the UAV and the waypoint (the scenario of
# Fig. 8.1). Positions are not given: six obstacles spread over the straight path 0.6 to 3 m ahead.
scenario: obstacles
waypoint_table: tables/ch8_waypoint_wind.h5
obstacle_table: tables/ch8_obstacle_safe.h5
controller: composed
obstacle_value: value    # (8.37) as printed: V_o includes each obstacle's time to safety; `hazard`
                         # uses V_o - T_o = M P(collision) (time counted once, as in (8.12))
form: consistent
buffer: 1000.0           # m of (8.39): M/10 (not given)
vehicle: {x: 0.0, y: 0.0, heading: 0.0}
waypoint: {x: 3.6, y: 0.0, sigma: 0.001}   # Brownian waypoint, the wind's intensity (not given)
obstacles:
  - {x: 0.7, y: 0.05}
  - {x: 1.2, y: -0.35}
  - {x: 1.5, y: 0.3}
  - {x: 2.1, y: -0.05}
  - {x: 2.6, y: 0.4}
  - {x: 2.9, y: -0.3}
timing:
  sample_time: 0.5       # Delta T (section 8.7)
  max_time: 200.0
