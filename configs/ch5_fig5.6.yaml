# Chapter 5, Fig. 5.6: a stationary obstacle (sigma = 0) on top of the waypoint. The vehicle
# should circle the obstacle at the distance where coming closer raises the hazard more than it
# saves time; the run ends at the time limit (timeout), not in a collision.
scenario: obstacles
waypoint_table: tables/ch5_waypoint.h5
obstacle_table: tables/ch5_obstacle.h5
controller: composed
form: consistent
vehicle: {x: 0.0, y: 0.0, heading: 0.0}
waypoint: {x: 1.0, y: 0.0, sigma: 0.0}
obstacles:
  - {x: 1.0, y: 0.0}     # on the waypoint
obstacle_sigma: 0.0      # stationary (section 5.6)
wind: 0.0
timing:
  sample_time: 0.1       # section 5.6
  max_time: 120.0
