# Chapter 5, Fig. 5.5: one Brownian obstacle (sigma = 0.039) between the vehicle and the waypoint;
# the combination (5.35)-(5.38) of the time T^h (5.15) and the hazard H^h (5.24).
scenario: obstacles
waypoint_table: tables/ch5_waypoint.h5    # T^h: (5.15) simulated, Fig. 5.3
obstacle_table: tables/ch5_obstacle.h5    # H^h (5.24), d = 0.1, M = 1e4, Fig. 5.4
controller: composed
form: consistent         # `text`: (5.38) as printed, each table's own chain step
vehicle: {x: 0.0, y: 0.0, heading: 0.0}
waypoint: {x: 1.2, y: 0.0, sigma: 0.0}    # fixed waypoint (5.1); positions not given
obstacles:
  - {x: 0.55, y: 0.03}   # on the straight path, a little to the left
obstacle_sigma: 0.039    # section 5.6
wind: 0.0                # no wind in chapter 5
timing:
  sample_time: 0.1       # section 5.6
  max_time: 120.0
