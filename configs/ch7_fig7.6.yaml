# Fig. 7.6-7.8 (section 7.5): blue B among 4 stochastic reds. The paper's starting configuration
# exists only as a picture; this one is like it: B (heading right) faces R1-R3 ahead of it while
# R4, off to the side and heading away from them, has the smallest expected time. One seeded run.
scenario: intercept
table: tables/ch7_tailchase.h5
group: blue
controller: lookahead
candidates: [-0.5, -0.4, -0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3, 0.4, 0.5]
blue: {x: 0.0, y: 0.0, heading: 0.0}
reds:
  - {x: 0.55, y: 0.15, heading: 180*deg}    # R1, red: ahead, coming head-on
  - {x: 0.75, y: -0.25, heading: 150*deg}   # R2, green
  - {x: 0.45, y: -0.45, heading: 120*deg}   # R3, magenta
  - {x: 0.2, y: 0.55, heading: 60*deg}      # R4, gray: to the left, heading away
timing:
  sample_time: 0.05
  max_time: 300
lookup: nearest
