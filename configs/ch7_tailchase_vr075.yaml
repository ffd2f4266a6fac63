# Chapter 7 (section 7.5), the more competitive case: v_R = 0.075 (the text reports four passes).
problem: tailchase
model:
  v_blue: 0.1
  v_red: 0.075
  sigma_red: sqrt(10*pi/180)     # sigma_R = sigma_B = sqrt(10 pi/180) (docs/model.md#noise-by-chapter)
  sigma_blue: sqrt(10*pi/180)
  controls_blue: [-0.5, 0.0, 0.5]
  controls_red: [-0.5, 0.0, 0.5] # the text gives no bound for R: the same as B's
  tail:                          # (7.14), (7.15)
    r_min: 0.05
    r_max: 0.15
    phi_max: 10*deg
    alpha_max: 20*deg
  penalty: 1.0e4
  avoidance: iterate
grid:                            # 100 points over [0.05, 2.04], 5-degree angles (docs/model.md#tail-sectors-and-grids)
  r: {lo: 0.05, hi: 2.04, points: 100}
  phi: {step: 5*deg}
  alpha: {step: 5*deg}
solver:
  # red's expected times reach hundreds of seconds and contract by ~1 - 1e-4 per sweep: 1e-5 on
  # max |dV| leaves an estimated error of ~0.1 s (see the tables' error_estimate), ample for the
  # comparison T_R < T_B, and saves ~20,000 sweeps per solve against 1e-6
  tol: 1.0e-5
