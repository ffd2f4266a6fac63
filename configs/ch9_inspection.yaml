# Chapter 9 (and 6): one blue UAV inspecting one red ground vehicle, section 9.3.
problem: inspection
model:
  v_blue: 0.1
  v_red: 0.05
  sigma_red: 10*deg          # sigma_R = 10 pi / 180 (docs/model.md#noise-by-chapter)
  controls: [-0.5, 0.0, 0.5] # u_max = 0.5
  tail:                      # (9.7): the first row of the grid, r <= r_min = 0.05
    r_max: 0.05
    phi_max: 10*deg
    alpha_max: 20*deg
  penalty: 1.0e4             # M of (9.15)
  penalty_set: complement    # P = near but not in the tail sector (docs/model.md#the-penalty-set-p)
  generator: consistent      # (1/2) sigma^2 d2/dalpha2 (docs/model.md#one-half-in-the-generator)
grid:                        # (9.19): 100 x 72 x 72
  r: {lo: 0.05, hi: 2.04, points: 100}
  phi: {step: 5*deg}
  alpha: {step: 5*deg}
solver:
  tol: 1.0e-6
