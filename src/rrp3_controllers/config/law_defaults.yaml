# Default gains of each control law: what the controller node declares for
# kp, kd, ... when the user gives none. Per joint (joint-space laws) or per
# base-frame axis (task-space laws). Stable and convergent at 1 kHz.
joint_pd_gravity:
  kp: [100.0, 400.0, 25.0]     # N m/rad, N/m, N m/rad
  kd: [20.0, 80.0, 5.0]        # N m s/rad, N s/m, N m s/rad
joint_inverse_dynamics:
  kp: [100.0, 100.0, 100.0]    # 1/s^2 (w_n = 10 rad/s)
  kd: [20.0, 20.0, 20.0]       # 1/s (critically damped)
