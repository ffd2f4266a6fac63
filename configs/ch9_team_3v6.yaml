# Section 9.6.3: three blue UAVs and six red ground vehicles, 1000 runs, sequential vs dynamic
# re-assignment on the same red trajectories (Fig. 9.11).
# The initial configuration of Fig. 9.10b exists only as a picture: these start poses are our choice
# like it (the three blues side by side, heading the same way; six reds spread in a group ahead of
# them with different headings), in the table's normalised units (v_B = 0.1, v_R = 0.05 from
# configs/ch9_inspection.yaml), headings in radians.
scenario: inspection
table: tables/ch9_inspection.h5
blues:
  - {x: 0.0, y: 0.6, heading: 0.0}
  - {x: 0.0, y: 0.0, heading: 0.0}
  - {x: 0.0, y: -0.6, heading: 0.0}
reds:
  - {x: 1.2, y: 0.9, heading: 60*deg}
  - {x: 1.6, y: 0.2, heading: 0.0}
  - {x: 1.3, y: -0.8, heading: -45*deg}
  - {x: 2.2, y: 0.8, heading: 150*deg}
  - {x: 2.4, y: -0.3, heading: -90*deg}
  - {x: 2.0, y: -1.2, heading: 180*deg}
modes: [sequential, dynamic]
p: 0.05                # section 9.6.1's value (9.6.3 gives none)
threshold: null        # C_ = the table's smallest non-zero expected time (section 9.5)
timing: {sample_time: 0.1, max_time: 3000}
