# Chapter 11, Fig. 11.3: a corridor of 24 stationary obstacles. The UAV starts at (0, 0.75) heading
# 0 and navigates by BFSC (section 11.5: the worst of the three searches, shown for the stationary
# scenes) to the waypoint at (3, 0.75). The text gives no obstacle positions: two walls of 12 along a
# gentle S-bend, 0.6 m apart centre to centre (0.4 m free between the discs), 0.2 m spacing (touching
# discs: the corridor has no gaps) - our layout.
scenario: navigation
table: tables/ch11_navigation.h5
search: {controller: bfsc, n_max: 5,     # section 11.5: n_max = 5, actions {-1, -0.5, 0, 0.5, 1}
         on_failure: planner}       # a failed search asks the planner for help (stationary scenes; docs/navigation.md)
vehicle: {x: 0.0, y: 0.75, heading: 0.0}
waypoint: {x: 3.0, y: 0.75}
obstacle_sigma: 0.0                      # stationary
timing: {sample_time: 0.1, max_time: 120.0}
obstacles:
  - {x: 0.450, y: 0.450}
  - {x: 0.650, y: 0.506}
  - {x: 0.850, y: 0.558}
  - {x: 1.050, y: 0.601}
  - {x: 1.250, y: 0.632}
  - {x: 1.450, y: 0.648}
  - {x: 1.650, y: 0.648}
  - {x: 1.850, y: 0.632}
  - {x: 2.050, y: 0.601}
  - {x: 2.250, y: 0.558}
  - {x: 2.450, y: 0.506}
  - {x: 2.650, y: 0.450}
  - {x: 0.450, y: 1.050}
  - {x: 0.650, y: 1.106}
  - {x: 0.850, y: 1.158}
  - {x: 1.050, y: 1.201}
  - {x: 1.250, y: 1.232}
  - {x: 1.450, y: 1.248}
  - {x: 1.650, y: 1.248}
  - {x: 1.850, y: 1.232}
  - {x: 2.050, y: 1.201}
  - {x: 2.250, y: 1.158}
  - {x: 2.450, y: 1.106}
  - {x: 2.650, y: 1.050}
