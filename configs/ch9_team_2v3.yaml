# Section 9.6.1 (= section 6.5), the illustrative example: two blue UAVs and three red ground vehicles
# (Figs. 6.5/6.6 = 9.7/9.8). The start poses exist only as a picture (Fig. 9.7A: "the two blue UAVs
# behind the three red ground vehicles"); these poses are our choice in that spirit, in the table's
# normalised units (v_B = 0.1, v_R = 0.05 from configs/ch9_inspection.yaml), headings in radians.
scenario: inspection
table: tables/ch9_inspection.h5
blues:
  - {x: 0.0, y: 0.2, heading: 0.0}
  - {x: 0.0, y: -0.2, heading: 0.0}
reds:
  - {x: 0.8, y: 0.35, heading: 10*deg}
  - {x: 0.9, y: -0.35, heading: -15*deg}
  - {x: 0.55, y: 0.0, heading: 30*deg}
modes: [sequential, dynamic]
p: 0.05                # section 9.6.1
threshold: null        # C_ = the table's smallest non-zero expected time (section 9.5)
timing: {sample_time: 0.1, max_time: 3000}
