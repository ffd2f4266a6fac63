# Section 4.6 claims, as a Monte Carlo study on chapter 4's own table (sigma_R = sigma_B = 10):
# red R flies its optimal control u_R^* toward blue's tail; blue B flies u_B^S (avoiding unsafe
# configurations, blue_avoids: true) or u_B^* (false). How often does R take B's tail, and how
# often and how fast does B take R's? Run both with the same seed: the same starts.
#   dubins-nav simulate duel configs/ch4_duel_mc.yaml --runs 1000 --set blue_avoids=false -o results/ch4_duel_plain
# configs/ch4_duel_mc_ch7noise.yaml: the same study on chapter 7's tables and noise.
scenario: duel
table: tables/ch4_tailchase.h5
blue_avoids: true
random_start:
  r: [0.1, 1.0]          # close starts: R can only reach B's tail when B passes near it (Fig. 4.4)
# both vehicles carry the heading noise their opponent's table assumes, (4.9) and (4.37)
blue_heading_noise: 10
red_heading_noise: 10
timing:
  sample_time: 0.05      # v_B dt = 0.005, a quarter of the table's dr
  max_time: 1000
lookup: nearest
