# Chapter 10 (10.16)-(10.24): orbit the target at d = 50 m, avoid one shadow obstacle of radius
# D = 5 m. Our consistent scales (docs/tracking.md): metres and seconds, v = 10 m/s, u_max =
# 0.3 rad/s (turn radius 33 m); r_T on the text's [10, 90] m; r_o on [2.5, 102.5] m (the text's
# [0.05, 2.04] and D = 0.1 read in units of d = 50 m: D = 5 m, obstacles 10 m apart on the shadow
# edges); running cost ((r_T - d) / 50 m)^2 in the same unit, M = 1e4 as the text, which then
# outweighs any turn away from the orbit; beta = 0.1 /s (a 10 s horizon: one U-turn at u_max).
# The grid is the largest this 2-core, 24 GiB machine solves in reasonable time (docs/tracking.md).
# `--set table=orbit` solves the (r_T, phi_T) circumnavigation table on the same model.
problem: tracking
table: shadow
model:
  v: 10.0
  u_max: 0.3
  d: 50.0
  beta: 0.1
  unit: 50.0
  sigma_T: 1.0
  sigma_o: 2.0
  D: 5.0
  penalty: 1.0e+4
grid:
  r_T: {lo: 10.0, hi: 90.0, points: 51}
  phi_T: {step: 5*deg}
  r_o: {lo: 2.5, hi: 102.5, points: 51}
  phi_o: {step: 5*deg}
solver: {tol: 1.0e-3, coarse_levels: 0}
