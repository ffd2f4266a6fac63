# Chapter 5, section 5.3 (Figs. 5.2, 5.3): the analytic minimum-time feedback (5.15)-(5.20) to a
# waypoint, discretized by simulating it from every cell until r_w <= R_min.
problem: waypoint
model:
  model: deterministic
  v: 0.1                 # section 5.6
  u_max: 0.5             # rho_min = v / u_max = 0.2
  sample_time: 0.01      # not given for the table: 0.01 s (v dt = 1 mm, 1/20 of dr); the
                         # recorded time is that of the first sample with r_w <= R_min
  max_time: 200.0
grid:                    # (5.21): R_min = 0.05, R_max = 2.04, dr = (R_max - R_min)/100 (101 points), 5 deg
  r: {lo: 0.05, hi: 2.04, points: 101}
  phi: {step: 5*deg}
