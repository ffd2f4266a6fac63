# Chapter 11, Fig. 11.5: 24 randomly placed, randomly moving obstacles (11.4)-(11.5) with the table's
# sigma_o = 0.039. The UAV starts at (-0.5, 0.75) heading 0 and navigates by BFSC to the waypoint at
# (2.5, 0.75). The text gives no area: obstacles uniform in [-0.5, 2.5] x [0, 1.5] (the box spanned
# by the start and the waypoint, 0.75 m either side of the route), none within 0.15 m of the start
# (the UAV "faces close-by obstacles") or of the waypoint - our choice.
scenario: navigation
table: tables/ch11_navigation.h5
search: {controller: bfsc, n_max: 5}
vehicle: {x: -0.5, y: 0.75, heading: 0.0}
waypoint: {x: 2.5, y: 0.75}
timing: {sample_time: 0.1, max_time: 120.0}
random:
  count: 24
  area: {x: [-0.5, 2.5], y: [0.0, 1.5]}
  clearance: 0.15
