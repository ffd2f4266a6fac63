# Chapter 8, section 8.7 (Fig. 8.5): the collision study. A 20 x 20 m area with the UAV at its
# centre heading 0, N Brownian obstacles (sigma_o = 0.038) and a Brownian waypoint drawn uniformly
# per run, the UAV not inside any obstacle (8.11) or the target disc (8.10) at the start; 1000
# runs per N (make fig-8.5 sets random.count = 100, 200, 400). Each run also flies the no-control
# reference of (8.44) on the same world with the same obstacle noise.
scenario: obstacles
waypoint_table: tables/ch8_waypoint_wind.h5    # V_w (8.18), sigma_w = 0.001
obstacle_table: tables/ch8_obstacle_safe.h5    # V_o (8.31), d = 0.1, M = 1e4
controller: composed     # (8.38)-(8.41)
obstacle_value: value    # (8.37) as printed: V_o includes each obstacle's time to safety; `hazard`
                         # uses V_o - T_o = M P(collision) (time counted once, as in (8.12))
form: consistent         # sum of the tables' generators over one common time (see
                         # control/composition.py); `text` = each table's own chain step as printed
buffer: 1000.0           # m of (8.39), not given: M/10, a look-ahead collision chance of about 10%
                         # (V_o > 1000 only within ~0.3 m of an obstacle ahead, Fig. 8.3)
vehicle: {x: 0.0, y: 0.0, heading: 0.0}   # the centre of the area, heading 0 (section 8.7)
waypoint:
  sigma: 0.001           # the waypoint's Brownian intensity is not given: the wind's, 0.001
# stopping rule (section 8.7): reached within R_min = 0.05 m of the waypoint (the waypoint table's
# first row), collided within d = 0.1 m of an obstacle centre (both checked along each step),
# timeout at timing.max_time
random:
  count: 100             # N; --set random.count=200 / 400
  area: {x: [-10, 10], y: [-10, 10]}      # 20 x 20 m, A = 400 m^2
  clear_start: true      # the UAV is in no A^i at the start (section 8.7); obstacles may overlap
                         # each other and the waypoint (the text asks only the UAV to be clear)
  waypoint: true
  walls: true            # obstacles and waypoint reflect at the walls (keeps the density uniform)
reference:
  enabled: true
  horizon: direct        # the straight flight lasts r_w(0) / v, the time of a direct flight to
                         # the waypoint (the theory flies "without control"; its length is not given)
timing:
  sample_time: 0.5       # Delta T (section 8.7)
  max_time: 600.0        # not given: 600 s, ~4x the longest direct flight (14.1 m / 0.1 m/s)
substeps: 4              # swept event check: 4 chords per turning step (sagitta 0.1 mm)
culling: scan            # one vectorised distance pass per step (faster than rebuilding a k-d tree
                         # each step at N <= 400: bench/obstacles.py); kdtree and none for comparison
