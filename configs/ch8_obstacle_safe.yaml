# Chapter 8, section 8.5 (Fig. 8.3): minimum expected time to the safe configuration (8.32)
# |phi_o| >= pi/2 with M on collision r_o <= d (8.31); reflective at R_max.
problem: obstacle
model:
  model: safe
  v: 0.1                 # section 8.7
  u_max: 0.5
  sigma_o: 0.038         # obstacle noise, sqrt(m/s)
  sigma_w: 0.001         # wind; relative noise sqrt(sigma_o^2 + sigma_w^2) (docs/model.md#noises-add-in-variance)
  d: 0.1
  penalty: 1.0e4         # M (section 8.7)
  controls: [-0.5, 0.0, 0.5]
  safe_half_angle: pi/2  # (8.32)
grid:                    # (8.28), section 8.7
  r: {lo: 0.05, hi: 2.04, points: 101}
  phi: {step: 5*deg}
solver:
  tol: 1.0e-6
