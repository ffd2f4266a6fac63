# Chapter 11, section 11.5: the waypoint-and-obstacle table (11.21)-(11.33) at the paper's resolution:
# dr_w = dr_o = (R_max - R_min)/100 on [0.05, 2.04] (101 points), 5-degree bearings, controls
# {-1, -0.5, 0, 0.5, 1}: 101 x 72 x 101 x 72 = 52.9 M cells. Peak memory is estimated and printed
# before anything is allocated (docs/navigation.md); the table is float32, chunked, gzip-compressed.
problem: navigation
model:
  v: 0.1
  u_max: 1.0
  sigma_o: 0.039         # obstacle mean speed 0.07 m/s
  d: 0.1                 # collision when r_o <= d
  penalty: 1.0e+4        # M
  controls: [-1.0, -0.5, 0.0, 0.5, 1.0]
grid:
  r_w: {lo: 0.05, hi: 2.04, points: 101}
  phi_w: {step: 5*deg}
  r_o: {lo: 0.05, hi: 2.04, points: 101}
  phi_o: {step: 5*deg}
solver:
  tol: 1.0e-6
  policy_sweeps: 2        # modified policy iteration: within one float32 step of plain VI's table (docs/navigation.md)
  krylov: false          # the time table by plain line sweeps: BiCGSTAB would take fewer sweeps but hold 8 float64 vectors a cell (docs/engine.md#memory)
  extrapolate: false     # no Aitken copies either: the lean 4-D solve, about 10 bytes a cell of the whole grid at its peak
  policy_iteration: false  # the value by modified policy iteration (policy_sweeps), not by BiCGSTAB evaluations: 15.6 s against 22.6 s at 51 x 36 x 51 x 36
  coarse_levels: 2       # start from the 51 x 36 x 51 x 36 and 26 x 18 x 26 x 18 solutions (docs/navigation.md)
