# Chapter 7 (section 7.5) at 2-degree angle steps (100 x 180 x 180), the table of ch7_tailchase.yaml
# on a grid 6.25 times larger: `make table-ch7-2deg`, about 17 minutes on 2 cores (docs/engine.md,
# "Chapter 7 at 2-degree steps"). Blue B (v = 0.1) takes the tail of red R (v = 0.05), avoiding every
# configuration from which R could take B's tail first (AvoidanceSet, Fig. 7.3).
problem: tailchase
model:
  v_blue: 0.1
  v_red: 0.05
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
grid:                            # 100 points over [0.05, 2.04], 2-degree angles
  r: {lo: 0.05, hi: 2.04, points: 100}
  phi: {step: 2*deg}
  alpha: {step: 2*deg}
solver:
  # red's expected times reach hundreds of seconds and contract by ~1 - 1e-4 per sweep: 1e-5 on
  # max |dV| leaves an estimated error of ~0.1 s (see the tables' error_estimate), ample for the
  # comparison T_R < T_B, and saves ~20,000 sweeps per solve against 1e-6
  tol: 1.0e-5
  # policy iteration gives up at this resolution (its evaluations are too inexact for the
  # near-constant slow tail); the value iteration after it then takes 8 fixed-policy sweeps per
  # Bellman sweep, each a third of the cost and removing as much of that tail: the red value in
  # 1,319 Bellman sweeps / 645 s, against ~40 minutes more after 4,210 plain sweeps / 739 s
  policy_sweeps: 8
