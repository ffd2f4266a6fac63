# A coarse chapter 6/9 inspection problem for `make demo`: 40 x 36 x 36 cells, well under a minute.
problem: inspection
model:
  v_blue: 0.1
  v_red: 0.05
  sigma_red: 10*deg
  controls: [-0.5, 0.0, 0.5]
  tail: {r_max: 0.05, phi_max: 10*deg, alpha_max: 20*deg}
  penalty: 1.0e4
grid:
  r: {lo: 0.05, hi: 2.04, points: 40}
  phi: {step: 10*deg}
  alpha: {step: 10*deg}
solver:
  tol: 1.0e-5
