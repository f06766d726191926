name: planar2r_operational_pd_gravity
description: "Other arms, planar 2R: PD control with gravity compensation in the operational space (the x-z plane)"
duration: 8.0
robot:
  description_file: package://rrp3_description/config/planar2r.yaml
simulator:
  initial_positions: [-0.7853981633974483, 1.5707963267948966]
  safe_damping: [200.0, 100.0]
controller:
  controller: operational_pd_gravity
  task_axes: xz
  x_desired: [1.1, 0.0, 0.6]
  trajectory_duration: 2.0
  kp: [3000.0, 3000.0]     # N/m, per task axis (x, z)
  kd: [1500.0, 1500.0]     # N s/m
