# A coarse chapter 7 tail chase: 40 x 36 x 36 cells, both roles and the avoidance iteration.
problem: tailchase
model:
  v_blue: 0.1
  v_red: 0.05
  sigma_red: sqrt(10*pi/180)
  sigma_blue: sqrt(10*pi/180)
  controls_blue: [-0.5, 0.0, 0.5]
  controls_red: [-0.5, 0.0, 0.5]
  tail: {r_min: 0.05, r_max: 0.15, phi_max: 10*deg, alpha_max: 20*deg}
  penalty: 1.0e4
  avoidance: iterate
grid:
  r: {lo: 0.05, hi: 2.04, points: 40}
  phi: {step: 10*deg}
  alpha: {step: 10*deg}
solver:
  tol: 1.0e-5
