# Section 4.6 claims, as a Monte Carlo study: red R flies its optimal control u_R^* toward blue's
# tail; blue B flies u_B^S (avoiding unsafe configurations, blue_avoids: true) or u_B^* (false).
# How often does R take B's tail, and how often and how fast does B take R's?
# The tables are chapter 7's (sigma_R = sigma_B = sqrt(10 pi/180)); configs/ch4_duel_mc.yaml runs the
# same study on chapter 4's own table (sigma = 10). Run both with the same seed: the same starts.
#   dubins-nav simulate duel configs/ch4_duel_mc_ch7noise.yaml --runs 1000 --set blue_avoids=false
scenario: duel
table: tables/ch7_tailchase.h5
blue_avoids: true
random_start:
  r: [0.1, 1.0]          # close starts: R can only reach B's tail when B passes near it (Fig. 4.4)
# both vehicles carry the heading noise their opponent's table assumes, (4.9) and (4.37); without
# it the duel is deterministic and most runs circle for ever (measured on the v_R = 0.075 table,
# 200 runs: 92% timeouts with avoidance, 88.5% without)
blue_heading_noise: sqrt(10*pi/180)
red_heading_noise: sqrt(10*pi/180)
timing:
  sample_time: 0.05      # v_B dt = 0.005, a quarter of the table's dr
  max_time: 1000        # long: mean times to a tail are ~2 min, and ~a third of the runs circle for long
lookup: nearest
