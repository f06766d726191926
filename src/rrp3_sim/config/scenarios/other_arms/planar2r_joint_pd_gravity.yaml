name: planar2r_joint_pd_gravity
description: "Other arms, planar 2R (Siciliano sec. 7.3.2): PD control with gravity compensation in joint space"
duration: 4.0
robot:
  description_file: package://rrp3_description/config/planar2r.yaml
simulator:
  initial_positions: [-0.7853981633974483, 1.5707963267948966]   # the arm's home
  safe_damping: [200.0, 100.0]
controller:
  controller: joint_pd_gravity
  q_desired: [0.3, 0.9]
  trajectory_duration: 2.0
  kp: [5000.0, 3000.0]     # N m/rad (w_n 5 rad/s on b11 = 200 kg m^2 at home)
  kd: [1400.0, 800.0]      # N m s/rad (zeta 0.7)
