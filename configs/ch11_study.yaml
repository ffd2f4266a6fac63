# Chapter 11, Figs. 11.6-11.8: collisions of BFS, DFS and BFSC against the number of randomly placed,
# randomly moving obstacles, N = 2, 4, ..., 50; n_max = 3 and actions {-1, 0, 1} (section 11.5: the
# text's reduced search, 39 tree nodes). Start (-1.5, 0) heading 0, waypoint (0, 0). Every run flies
# the three searches on the same world and obstacle motion (common random numbers); run k places
# counts[k % 25] obstacles, so --runs 5000 gives 200 runs per N. The obstacle noise is set per
# figure with --set obstacle_sigma=0.039 / 0.0273 / 0.0039 (the table keeps sigma_o = 0.039).
# The text gives no area: obstacles uniform in the 3.5 m square [-2.5, 1] x [-1.75, 1.75] centred
# on the route, none within 0.3 m of the start or the waypoint - our choice.
scenario: navigation
table: tables/ch11_navigation.h5
search: {controller: bfs, n_max: 3, actions: [-1.0, 0.0, 1.0]}
compare: [dfs, bfsc]
vehicle: {x: -1.5, y: 0.0, heading: 0.0}
waypoint: {x: 0.0, y: 0.0}
timing: {sample_time: 0.1, max_time: 60.0}   # 4x the direct flight (15 s); wandering runs end as timeouts
random:
  counts: [2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30, 32, 34, 36, 38, 40, 42, 44, 46, 48, 50]
  area: {x: [-2.5, 1.0], y: [-1.75, 1.75]}
  clearance: 0.3
