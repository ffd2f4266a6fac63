# Small demo and test grid (16 x 18 x 16 x 18 = 82,944 cells) of ../ch11_navigation.yaml.
# Chapter 11 (11.21)-(11.33): reach the waypoint disc r_w <= R_min while avoiding one Brownian
# obstacle of radius d; V, control, expected time T (11.36), hazard H = V - T (11.37), P = H/M (11.40).
problem: navigation
model:
  v: 0.1                 # section 11.5
  u_max: 1.0
  sigma_o: 0.039         # obstacle mean speed 0.07 m/s (section 11.5)
  d: 0.1
  penalty: 1.0e+4
  controls: [-1.0, 0.0, 1.0]
grid:                    # coarser than the paper's 101 x 72 x 101 x 72
  r_w: {lo: 0.05, hi: 2.04, points: 16}
  phi_w: {step: 20*deg}
  r_o: {lo: 0.05, hi: 2.04, points: 16}
  phi_o: {step: 20*deg}
solver:
  tol: 1.0e-6
