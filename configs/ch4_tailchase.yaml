# Chapter 4 (section 4.6): the same pursuit with chapter 4's one-pass unsafe set (Fig. 4.5).
problem: tailchase
model:
  v_blue: 0.1
  v_red: 0.05
  sigma_red: 10              # sigma_R = sigma_B = 10 as section 4.6 states (docs/model.md#noise-by-chapter)
  sigma_blue: 10
  controls_blue: [-0.5, 0.0, 0.5]  # chapter 4 gives no turn-rate bound: chapter 7's
  controls_red: [-0.5, 0.0, 0.5]
  tail: {r_min: 0.05, r_max: 0.15, phi_max: 10*deg, alpha_max: 20*deg}
  penalty: 1.0e4
  avoidance: once
grid:
  r: {lo: 0.05, hi: 2.04, points: 100}
  phi: {step: 5*deg}
  alpha: {step: 5*deg}
solver:
  tol: 1.0e-6
  krylov: false          # stiff noise: the time tables are transport-like and BiCGSTAB gives up (docs/engine.md)
