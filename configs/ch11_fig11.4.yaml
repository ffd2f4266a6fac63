# Chapter 11, Fig. 11.4: a semicircular wall of 12 stationary obstacles. The UAV starts at
# (-0.75, 0) heading 0, facing the wall, and navigates by BFSC to the waypoint at (1, 0). The text
# gives no positions: 12 obstacles on the half circle of radius 0.45 m around the start, from
# -90 to +90 degrees (0.13 m apart: the discs overlap, the wall has no gap) - our layout.
scenario: navigation
table: tables/ch11_navigation.h5
search: {controller: bfsc, n_max: 5,
         on_failure: planner}   # asks the planner for help: without it the UAV flies into the wall
vehicle: {x: -0.75, y: 0.0, heading: 0.0}
waypoint: {x: 1.0, y: 0.0}
obstacle_sigma: 0.0
timing: {sample_time: 0.1, max_time: 120.0}
obstacles:
  - {x: -0.750, y: -0.450}
  - {x: -0.623, y: -0.432}
  - {x: -0.507, y: -0.379}
  - {x: -0.410, y: -0.295}
  - {x: -0.341, y: -0.187}
  - {x: -0.305, y: -0.064}
  - {x: -0.305, y: 0.064}
  - {x: -0.341, y: 0.187}
  - {x: -0.410, y: 0.295}
  - {x: -0.507, y: 0.379}
  - {x: -0.623, y: 0.432}
  - {x: -0.750, y: 0.450}
