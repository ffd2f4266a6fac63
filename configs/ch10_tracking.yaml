# Chapter 10 (10.16)-(10.24): orbit the target at d = 50 m, avoid one shadow obstacle of radius
# D = 5 m. Our consistent scales (docs/tracking.md): metres and seconds, v = 10 m/s, u_max =
# 0.3 rad/s (turn radius 33 m) as the text. Its obstacle numbers read in units of d = 50 m:
# r_o on [0.05, 2.04] -> [2.5, 102.5] m, D = 0.1 -> 5 m (obstacles 10 m apart on the shadow
# edges), sigma_T = 0.05 -> 2.5 m/sqrt(s), sigma_o = 0.039 -> 1.95 m/sqrt(s). The running cost is
# (r_T - d)^2 in m^2 with M = 1e4 as written; beta = 0.1 /s (a 10 s horizon: one U-turn at u_max).
# r_T reaches 170 m (the text: 90) so that a UAV that fell behind a moving target is still on the
# table. 81 x 72 x 51 x 72 = 21.4 M cells: the largest grid this 2-core, 24 GiB machine solves in
# reasonable time (docs/tracking.md). `--set table=orbit` solves the (r_T, phi_T) table.
problem: tracking
table: shadow
model:
  v: 10.0
  u_max: 0.3
  d: 50.0
  beta: 0.1
  unit: 1.0
  sigma_T: 2.5
  sigma_o: 1.95
  D: 5.0
  penalty: 1.0e+4
grid:
  r_T: {lo: 10.0, hi: 170.0, points: 81}
  phi_T: {step: 5*deg}
  r_o: {lo: 2.5, hi: 102.5, points: 51}
  phi_o: {step: 5*deg}
# policy_sweeps 2: modified policy iteration, 1.71x faster on this table, within one float32 step
# of plain value iteration's (docs/tracking.md); policy iteration is slower on this discounted
# table (41x36x26x36: 304 sweeps / 11.4 s against 71 x 3 / 7.3 s, docs/engine.md)
solver: {tol: 1.0e-3, coarse_levels: 2, policy_sweeps: 2, policy_iteration: false}
