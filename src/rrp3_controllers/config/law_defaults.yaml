# Default gains of each control law: what the controller node declares for
# kp, kd, ... when the user gives none. Per joint (joint-space laws) or per
# base-frame axis (task-space laws). Stable and convergent at 1 kHz; the
# compliance and force laws also in contact with an elastic wall of any
# stiffness from 500 to 5000 N/m (test_laws_closed_loop.py sweeps it).
joint_pd_gravity:
  kp: [100.0, 400.0, 25.0]     # N m/rad, N/m, N m/rad
  kd: [20.0, 80.0, 5.0]        # N m s/rad, N s/m, N m s/rad
joint_inverse_dynamics:
  kp: [100.0, 100.0, 100.0]    # 1/s^2 (w_n = 10 rad/s)
  kd: [20.0, 20.0, 20.0]       # 1/s (critically damped)
operational_pd_gravity:
  kp: [1000.0, 1000.0, 1000.0] # N/m
  kd: [100.0, 100.0, 100.0]    # N s/m (zeta 0.8-1.1 for the arm's 2-4 kg task-space inertia)
operational_inverse_dynamics:
  kp: [100.0, 100.0, 100.0]    # 1/s^2 (w_n = 10 rad/s)
  kd: [20.0, 20.0, 20.0]       # 1/s (critically damped)
compliance:
  kp: [1000.0, 1000.0, 1000.0] # N/m (passive: base axes; active: desired-frame axes)
  kd: [100.0, 100.0, 100.0]    # N s/m
force_inner_position:
  md: [1.0, 1.0, 1.0]          # kg
  kp: [400.0, 400.0, 400.0]    # N/m (free space: w_n = 20 rad/s)
  kd: [40.0, 40.0, 40.0]       # N s/m (free space: critically damped)
  kf: [0.001, 0.001, 0.001]    # m/N
  ki: [0.01, 0.01, 0.01]       # m/(N s): PI; [0, 0, 0] gives the P scheme
force_inner_velocity:
  md: [1.0, 1.0, 1.0]          # kg
  kp: [400.0, 400.0, 400.0]    # N/m
  kd: [30.0, 30.0, 30.0]       # N s/m
  kf: [0.001, 0.001, 0.001]    # m/N (K_P K_F = 0.4: w = 14-45 rad/s for K = 500-5000 N/m)
parallel_force_position:
  md: [1.0, 1.0, 1.0]          # kg
  kp: [400.0, 400.0, 400.0]    # N/m
  kd: [40.0, 40.0, 40.0]       # N s/m
  kf: [0.001, 0.001, 0.001]    # m/N
  ki: [0.01, 0.01, 0.01]       # m/(N s)
impedance:
  md: [1.0, 1.0, 1.0]          # kg
  kd: [28.0, 28.0, 28.0]       # N s/m (free space: zeta 0.7)
  kp: [400.0, 400.0, 400.0]    # N/m (free space: w_n = 20 rad/s)
admittance:
  md: [5.0, 5.0, 5.0]          # kg: the impedance filter (admittance.mass)
  kd: [140.0, 140.0, 140.0]    # N s/m (free space: zeta 0.7; admittance.damping_ratio)
  kp: [400.0, 400.0, 400.0]    # N/m (admittance.stiffness)
  kp_inner: [2500.0, 2500.0, 2500.0]   # 1/s^2: the inner motion loop (w_n = 50 rad/s)
  kd_inner: [100.0, 100.0, 100.0]      # 1/s (critically damped)
hybrid_force_motion:
  kp: [100.0, 100.0, 100.0]    # 1/s^2, motion subspace (w_n = 10 rad/s)
  kd: [20.0, 20.0, 20.0]       # 1/s (critically damped)
  force_kp: 0.4                # m/(s^2 N): w = 14-45 rad/s for K = 500-5000 N/m
  force_kd: 30.0               # 1/s
adaptive:
  kd: [20.0, 40.0, 5.0]        # N m s/rad, N s/m, N m s/rad
  lambda: [5.0, 5.0, 5.0]      # 1/s
  adaptation_gain: [5.0, 2.0, 2.0, 2.0, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05]   # per m, m c, I_o
