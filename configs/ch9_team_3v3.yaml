# Section 9.6.2: three blue UAVs and three red ground vehicles, 1000 runs, sequential vs dynamic
# re-assignment on the same red trajectories (Fig. 9.9).
# The initial configuration of Fig. 9.10a exists only as a picture: these start poses are our choice
# like it (the three blues side by side, heading the same way; the three reds in a group ahead of them
# with different headings, one coming toward the blues), in the table's normalised units (v_B = 0.1,
# v_R = 0.05 from configs/ch9_inspection.yaml), headings in radians.
scenario: inspection
table: tables/ch9_inspection.h5
blues:
  - {x: 0.0, y: 0.6, heading: 0.0}
  - {x: 0.0, y: 0.0, heading: 0.0}
  - {x: 0.0, y: -0.6, heading: 0.0}
reds:
  - {x: 2.1, y: 0.5, heading: 45*deg}
  - {x: 2.5, y: -0.2, heading: -30*deg}
  - {x: 1.8, y: -0.6, heading: 160*deg}
modes: [sequential, dynamic]
p: 0.05                # section 9.6.1's value (9.6.2 gives none)
threshold: null        # C_ = the table's smallest non-zero expected time (section 9.5)
timing: {sample_time: 0.1, max_time: 3000}
