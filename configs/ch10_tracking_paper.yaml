# Chapter 10 at the text's resolution (section 10.6): 200 x 360 x 100 x 126 = 907,200,000 cells
# (phi_o: 126 points, 0.0499 rad, the nearest to the text's 0.05 rad that divides 2 pi), r_T on
# the text's [10, 90] m. The model of configs/ch10_tracking.yaml. `dubins-nav solve tracking`
# prints the memory and time estimate before it starts.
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
  r_T: {lo: 10.0, hi: 90.0, points: 200}
  phi_T: {step: 1*deg}
  r_o: {lo: 2.5, hi: 102.5, points: 100}
  phi_o: {points: 126}
# modified policy iteration by plain line sweeps as configs/ch10_tracking.yaml (no BiCGSTAB evaluations, no Aitken copies): the lean 4-D solve,
# about 6 bytes a cell at its peak (docs/engine.md#memory); `--dry-run` prints the memory and time
solver: {tol: 1.0e-3, coarse_levels: 2, extrapolate: false, policy_iteration: false, policy_sweeps: 2}
