# Section 7.5 as a Monte Carlo study: blue B among 4 stochastic reds (v_R = 0.05, heading noise
# sigma_R = sqrt(10 pi/180), the table's), B on the one-step look-ahead (7.48)-(7.49) over the
# finer control set of section 7.5. Compare with the baseline that flies the one-on-one control
# toward the red of least expected time and ignores the others' hazards (same seed: the same
# starts and red trajectories):
#   dubins-nav simulate intercept configs/ch7_intercept_mc.yaml --runs 1000 --set controller=nearest -o results/ch7_intercept_nearest
scenario: intercept
table: tables/ch7_tailchase.h5
group: blue                 # with the avoidance set (Fig. 7.3)
controller: lookahead
candidates: [-0.5, -0.4, -0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3, 0.4, 0.5]
blue: {x: 0.0, y: 0.0, heading: 0.0}
random_start:               # the section gives no distribution: reds 0.3-1.5 from B, any bearing and
  r: [0.3, 1.5]             # heading, at least 0.2 apart (the paper's examples start within ~1.5)
  count: 4
  separation: 0.2
timing:
  sample_time: 0.05
  max_time: 300
lookup: nearest
