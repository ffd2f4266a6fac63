# Chapter 8, section 8.4 (Fig. 8.2): minimum expected time to the waypoint disc r_w <= R_min
# under Brownian wind, (8.6)-(8.7), (8.18), diagonal diffusion (docs/model.md#diagonal-diffusion).
problem: waypoint
model:
  model: wind
  v: 0.1                 # section 8.7
  u_max: 0.5
  sigma_w: 0.001         # wind intensity, sqrt(m/s)
  controls: [-0.5, 0.0, 0.5]
grid:                    # (8.28), section 8.7: dr = (R_max - R_min)/100 (101 points), dphi = 5 deg
  r: {lo: 0.05, hi: 2.04, points: 101}
  phi: {step: 5*deg}
solver:
  tol: 1.0e-6
  init: above            # from an upper bound on the deterministic time (not M: no penalty set)
