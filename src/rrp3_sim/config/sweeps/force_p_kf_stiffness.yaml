# The P force loop (report 5.6.1, C_F = K_F): its steady force error over the
# force gain K_F and the wall's stiffness K, beside the analytic value
# (f_d.n - K (x_r - x_d).n) / (1 + K_F K) that analysis/theory.py predicts.
#   sweep force_p_kf_stiffness --out runs/sweep_force_p
scenario: force_inner_position_p
grid:
  controller.kf: [0.0005, 0.001, 0.002, 0.004]          # m/N, every axis
  simulator.wall.stiffness: [500.0, 1000.0, 2000.0, 4000.0]   # N/m
figures:
  - {metric: theory.1.measured, theory: theory.1.predicted, label: "steady force error along n [N]"}
  - {metric: force.steady_measured.1, theory: theory.0.predicted.1, label: "steady force f_y [N]"}
  - error.final_norm
