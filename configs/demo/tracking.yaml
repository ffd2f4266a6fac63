# A small chapter 10 table for the demo and the tests (12 x 16 x 12 x 16 = 36,864 cells).
problem: tracking
table: shadow
model: {v: 10.0, u_max: 0.3, d: 50.0, beta: 0.1, unit: 1.0, sigma_T: 2.5, sigma_o: 1.95, D: 5.0, penalty: 1.0e+4}
grid:
  r_T: {lo: 10.0, hi: 90.0, points: 12}
  phi_T: {points: 16}
  r_o: {lo: 2.5, hi: 62.5, points: 12}
  phi_o: {points: 16}
solver: {tol: 1.0e-4, coarse_levels: 0}
