# Chapter 5, section 5.4 (Fig. 5.4): expected collision hazard H (5.24) with one Brownian
# obstacle; H = M on r_o <= d, absorbing H = 0 beyond R_max; P(collision) = H / M (5.34).
problem: obstacle
model:
  model: hazard
  v: 0.1                 # section 5.6
  u_max: 0.5
  sigma_o: 0.039         # obstacle noise, sqrt(m/s)
  sigma_w: 0.0           # no wind in chapter 5
  d: 0.1                 # obstacle radius (section 5.6)
  penalty: 1.0e4         # M: not given in chapter 5; chapter 8's value
  controls: [-0.5, 0.0, 0.5]
grid:                    # (5.21), as for the waypoint table
  r: {lo: 0.05, hi: 2.04, points: 101}
  phi: {step: 5*deg}
solver:
  tol: 1.0e-6
