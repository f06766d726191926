name: planar2r_joint_inverse_dynamics
description: "Other arms, planar 2R: inverse dynamics control in joint space, a set-point step (error dynamics e'' + K_D e' + K_P e = 0)"
duration: 3.0
robot:
  description_file: package://rrp3_description/config/planar2r.yaml
simulator:
  initial_positions: [-0.7853981633974483, 1.5707963267948966]
  safe_damping: [200.0, 100.0]
controller:
  controller: joint_inverse_dynamics
  q_desired: [-0.4853981633974483, 1.2707963267948966]   # home + (0.3, -0.3) rad
  kp: [25.0, 25.0]         # 1/s^2 (w_n = 5 rad/s)
  kd: [6.0, 6.0]           # 1/s (zeta = 0.6: 9.5 % overshoot)
