# The parameters of the controller node (ros2 run rrp3_controllers controller):
# the one place each is defined. The node declares them from this file (type,
# default, description, read-only, the validation text in its descriptor);
# `controller --help`, the scenario loader, fast mode and sweeps read it too
# (rrp3_ros.settings).
#
# Format: generate_parameter_library's YAML, as ros2_controllers write it. The
# top key is the node; each parameter has `type` (bool, int, double, string
# and their _array), `default_value`, `description`, `read_only` and
# `validation` (bounds<>, lower_bounds<>, gt<>, one_of<>, fixed_size<>,
# lower_element_bounds<>, element_bounds<>, ...; rrp3_ros.settings lists what
# it checks). Besides the validation entries every double is finite, and the
# node adds its own checks (the law's constructor, the joint limits of
# q_desired, a rotation matrix, TOPIC=N entries).
#
# Which parameters a node declares: the ones the node itself reads
# (controller, expected_subscribers, trajectory_duration,
# robot_description_file, payload_mass: every parameter that no law names)
# and the ones its law names in its class attribute `parameters`
# (rrp3_controllers/laws/).
#
# Per-law defaults: the second top key, `laws`, holds each law's default gains
# (law -> {parameter: value}). A law's parameter without an entry there takes
# the parameter's `default_value` (the targets, f_desired, the compliance
# settings are the same for every law). A new law parameter: its entry under
# `controller` here (and its default under `laws` if it depends on the law),
# and its name in the law's `parameters`; nothing else.
#
# A params file of the defaults, to copy and edit: `controller --print-params`
# (the default law) or `controller --print-params LAW` prints one.
controller:
  controller:
    type: string
    default_value: joint_pd_gravity
    read_only: true
    description: "The control law (rrp3_controllers.laws.LAWS; `controller --help` lists them)."
  expected_subscribers:
    type: string_array
    default_value: ["/effort_controller/commands=1"]
    read_only: true
    description: >-
      Before the first answer, wait until each listed publisher has matched this many
      subscribers: entries TOPIC=N, TOPIC one of /effort_controller/commands,
      /controller/state ([""] = none; e.g. /effort_controller/commands=2 for a simulator and
      a recorder). The runner sets it.
  trajectory_duration:
    type: double
    default_value: 0.0
    description: >-
      Seconds of a quintic move from the first measured state (or the state at a change of
      target) to the target, in the law's space; 0 = a step.
    validation:
      gt_eq<>: [0.0]
  robot_description:
    type: string
    default_value: ""
    read_only: true
    description: >-
      The robot as URDF text, as robot_state_publisher and ros2_control take it; when non-empty
      it wins over robot_description_file.
  tip_link:
    type: string
    default_value: ""
    read_only: true
    description: >-
      The URDF link the controlled chain ends at (the end-effector); empty = the URDF's only
      leaf. Not for a robot YAML (one chain already).
  robot_description_file:
    type: string
    default_value: ""
    read_only: true
    description: >-
      The robot the controller believes (its model): a robot YAML (DH) or a .urdf; empty = the
      packaged robot.yaml.
      The simulator keeps its own.
  check_inertia:
    type: bool
    default_value: true
    read_only: true
    description: >-
      Refuse a model whose link inertias are physically invalid (not positive definite, or
      breaking the triangle inequality); false accepts a published model as it is (the
      classic Puma 560).
  payload_mass:
    type: double
    default_value: 0.0
    read_only: true
    description: >-
      kg: a point mass at the end-effector origin added to the last link of the
      controller's model.
    validation:
      gt_eq<>: [0.0]
  q_desired:
    type: double_array
    default_value: [0.5, -0.1, 0.5]
    description: >-
      Joint-space target [rad | m] (joint-space laws), one per joint of the controller's
      model, inside its joint limits; the default is the report arm's (3 joints): give it for
      another arm.
  x_desired:
    type: double_array
    default_value: [0.4, -0.45, 0.15]
    description: >-
      End-effector position target [m, base_link] (task-space laws; the default is reached
      at q = (0, -0.09, 0), on the default wall's plane). An unreachable one is accepted
      with a warning naming the reason; the arm then stops at the workspace boundary.
    validation:
      fixed_size<>: [3]
  kp:
    type: double_array
    default_value: [100.0, 100.0, 100.0]
    description: >-
      Proportional gains: joint-space laws, one per joint or one value for every joint;
      task-space laws, one per base-frame axis.
    validation:
      not_empty<>: []
      lower_element_bounds<>: [0.0]
  kd:
    type: double_array
    default_value: [20.0, 20.0, 20.0]
    description: >-
      Derivative gains: joint-space laws, one per joint or one value for every joint;
      task-space laws, one per base-frame axis.
    validation:
      not_empty<>: []
      lower_element_bounds<>: [0.0]
  kf:
    type: double_array
    default_value: [0.001, 0.001, 0.001]
    description: "Force gains K_F per base-frame axis [m/N]."
    validation:
      fixed_size<>: [3]
      lower_element_bounds<>: [0.0]
  ki:
    type: double_array
    default_value: [0.01, 0.01, 0.01]
    description: >-
      Integral force gains K_I per axis [m/(N s)]; > 0 makes C_F a PI (zero steady force
      error), 0 a P.
    validation:
      fixed_size<>: [3]
      lower_element_bounds<>: [0.0]
  md:
    type: double_array
    default_value: [1.0, 1.0, 1.0]
    description: "Desired mass M_d per base-frame axis [kg], > 0."
    validation:
      fixed_size<>: [3]
  f_desired:
    type: double_array
    default_value: [0.0, 10.0, 0.0]
    description: >-
      Desired contact force [N, base_link], as /ft_sensor/wrench reads it: the
      environment's force on the end-effector (pushing into a wall of outward normal n with
      10 N: 10 n; the default: 10 N against the default wall, whose normal is +y).
    validation:
      fixed_size<>: [3]
  compliance_mode:
    type: string
    default_value: passive
    description: >-
      passive (error and gains in the base frame) or active (in the desired frame
      orientation_desired).
    validation:
      one_of<>: [[passive, active]]
  orientation_desired:
    type: double_array
    default_value: [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    description: >-
      A rotation matrix, 9 numbers row-major: R_d of active compliance (its compliance frame);
      the desired end-effector orientation of the operational laws, a 6-D task on an arm of
      n >= 6 joints (their default [] = a position task).
    validation:
      size_lt<>: [10]
  orientation_kp:
    type: double_array
    default_value: [100.0]
    description: >-
      Operational laws with orientation_desired: orientation gains per base-frame axis of the
      rotation (3 values or one) [N m (PD + gravity) | 1/s^2 (inverse dynamics)].
    validation:
      lower_element_bounds<>: [0.0]
  orientation_kd:
    type: double_array
    default_value: [20.0]
    description: >-
      Operational laws with orientation_desired: angular-velocity gains (3 values or one)
      [N m s | 1/s].
    validation:
      lower_element_bounds<>: [0.0]
  task_axes:
    type: string
    default_value: xyz
    description: >-
      Task-space laws: the regulated components of the end-effector position, distinct
      letters of "xyz" in any order (components, gains and ~/state in x, y, z order);
      x_desired stays a 3-D point. An arm of n < 3 joints needs at most n, e.g. xz for a
      planar arm. Gains per task axis: one value, one per task axis or 3 (x, y, z).
  q_rest:
    type: double_array
    default_value: []
    description: >-
      Task-space laws on a redundant arm (n joints > task components): the rest pose of the
      null-space posture term [rad | m, per joint]; [] = the robot's home pose.
  posture_kp:
    type: double_array
    default_value: [10.0]
    description: >-
      Null-space posture stiffness K_Pn per joint (n values or one) [N m/rad | N/m for the
      PD-type laws, 1/s^2 for the inverse-dynamics ones]; unused unless redundant.
    validation:
      lower_element_bounds<>: [0.0]
  posture_kd:
    type: double_array
    default_value: [2.0]
    description: >-
      Null-space posture damping K_Dn per joint (n values or one) [N m s/rad | N s/m, or
      1/s]; unused unless redundant.
    validation:
      lower_element_bounds<>: [0.0]
  kp_inner:
    type: double_array
    default_value: [2500.0, 2500.0, 2500.0]
    description: "Admittance: gains K_Pc of the inner motion loop per base-frame axis [1/s^2]."
    validation:
      fixed_size<>: [3]
      lower_element_bounds<>: [0.0]
  kd_inner:
    type: double_array
    default_value: [100.0, 100.0, 100.0]
    description: "Admittance: gains K_Dc of the inner motion loop per base-frame axis [1/s]."
    validation:
      fixed_size<>: [3]
      lower_element_bounds<>: [0.0]
  force_kp:
    type: double
    default_value: 0.4
    description: "Hybrid force/motion: force gain along the constraint normal [m/(s^2 N)]."
    validation:
      gt_eq<>: [0.0]
  force_kd:
    type: double
    default_value: 30.0
    description: "Hybrid force/motion: damping along the constraint normal [1/s]."
    validation:
      gt_eq<>: [0.0]
  constraint_normal:
    type: double_array
    default_value: [0.0, 0.0, 0.0]
    description: >-
      Hybrid force/motion: the force-controlled axis [base_link]; (0, 0, 0) = the direction
      of f_desired. Motion is controlled in the plane across it.
    validation:
      fixed_size<>: [3]
  lambda:
    type: double_array
    default_value: [5.0, 5.0, 5.0]
    description: "Adaptive: Lambda per joint [1/s] (sigma = q~' + Lambda q~)."
    validation:
      fixed_size<>: [3]
      lower_element_bounds<>: [0.0]
  adaptation_gain:
    type: double_array
    default_value: [5.0, 2.0, 2.0, 2.0, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05]
    description: >-
      Adaptive: K_pi^-1, 10 values, one per kind of inertial parameter (m, m c_x, m c_y,
      m c_z, I_xx, I_xy, I_xz, I_yy, I_yz, I_zz about the link frame), for every link.
    validation:
      fixed_size<>: [10]
      lower_element_bounds<>: [0.0]

# Default gains of each law: what the node declares for kp, kd, ... when the
# user gives none. Per joint (joint-space laws) or per base-frame axis
# (task-space laws). Stable and convergent at 1 kHz; the compliance and force
# laws also in contact with an elastic wall of any stiffness from 500 to
# 5000 N/m (test_laws_closed_loop.py sweeps it).
laws:
  joint_pd_gravity:
    kp: [100.0, 400.0, 25.0]     # N m/rad, N/m, N m/rad (the report arm's: give kp for another)
    kd: [20.0, 80.0, 5.0]        # N m s/rad, N s/m, N m s/rad (likewise)
  joint_inverse_dynamics:
    kp: [100.0]                  # 1/s^2, every joint (w_n = 10 rad/s): any arm
    kd: [20.0]                   # 1/s (critically damped)
  operational_pd_gravity:
    kp: [1000.0, 1000.0, 1000.0] # N/m
    kd: [100.0, 100.0, 100.0]    # N s/m (zeta 0.8-1.1 for the arm's 2-4 kg task-space inertia)
    orientation_desired: []      # a position task; 9 numbers (n >= 6): a 6-D task
    orientation_kp: [50.0]       # N m (per rad of the quaternion error)
    orientation_kd: [5.0]        # N m s
    posture_kp: [10.0]           # N m/rad | N/m (redundant arms)
    posture_kd: [2.0]            # N m s/rad | N s/m
  operational_inverse_dynamics:
    kp: [100.0, 100.0, 100.0]    # 1/s^2 (w_n = 10 rad/s)
    kd: [20.0, 20.0, 20.0]       # 1/s (critically damped)
    orientation_desired: []      # a position task; 9 numbers (n >= 6): a 6-D task
    orientation_kp: [200.0]      # 1/s^2 (e_O ~ theta / 2: w_n = sqrt(200 / 2) = 10 rad/s)
    orientation_kd: [20.0]       # 1/s (critically damped)
    posture_kp: [25.0]           # 1/s^2 (redundant arms: w_n = 5 rad/s)
    posture_kd: [10.0]           # 1/s (critically damped)
  compliance:
    kp: [1000.0, 1000.0, 1000.0] # N/m (passive: base axes; active: desired-frame axes)
    kd: [100.0, 100.0, 100.0]    # N s/m
  force_inner_position:
    md: [1.0, 1.0, 1.0]          # kg
    kp: [400.0, 400.0, 400.0]    # N/m (free space: w_n = 20 rad/s)
    kd: [40.0, 40.0, 40.0]       # N s/m (free space: critically damped)
    kf: [0.001, 0.001, 0.001]    # m/N
    ki: [0.01, 0.01, 0.01]       # m/(N s): PI; [0, 0, 0] gives the P scheme
    posture_kp: [25.0]           # 1/s^2 (redundant arms: w_n = 5 rad/s)
    posture_kd: [10.0]           # 1/s
  force_inner_velocity:
    md: [1.0, 1.0, 1.0]          # kg
    kp: [400.0, 400.0, 400.0]    # N/m
    kd: [30.0, 30.0, 30.0]       # N s/m
    kf: [0.001, 0.001, 0.001]    # m/N (K_P K_F = 0.4: w = 14-45 rad/s for K = 500-5000 N/m)
    posture_kp: [25.0]           # 1/s^2 (redundant arms: w_n = 5 rad/s)
    posture_kd: [10.0]           # 1/s
  parallel_force_position:
    md: [1.0, 1.0, 1.0]          # kg
    kp: [400.0, 400.0, 400.0]    # N/m
    kd: [40.0, 40.0, 40.0]       # N s/m
    kf: [0.001, 0.001, 0.001]    # m/N
    ki: [0.01, 0.01, 0.01]       # m/(N s)
    posture_kp: [25.0]           # 1/s^2 (redundant arms: w_n = 5 rad/s)
    posture_kd: [10.0]           # 1/s
  impedance:
    md: [1.0, 1.0, 1.0]          # kg
    kd: [28.0, 28.0, 28.0]       # N s/m (free space: zeta 0.7)
    kp: [400.0, 400.0, 400.0]    # N/m (free space: w_n = 20 rad/s)
    posture_kp: [25.0]           # 1/s^2 (redundant arms: w_n = 5 rad/s)
    posture_kd: [10.0]           # 1/s
  admittance:
    md: [5.0, 5.0, 5.0]          # kg: the impedance filter (admittance.mass)
    kd: [140.0, 140.0, 140.0]    # N s/m (free space: zeta 0.7; admittance.damping_ratio)
    kp: [400.0, 400.0, 400.0]    # N/m (admittance.stiffness)
    kp_inner: [2500.0, 2500.0, 2500.0]   # 1/s^2: the inner motion loop (w_n = 50 rad/s)
    kd_inner: [100.0, 100.0, 100.0]      # 1/s (critically damped)
    posture_kp: [25.0]           # 1/s^2 (redundant arms: w_n = 5 rad/s)
    posture_kd: [10.0]           # 1/s
  hybrid_force_motion:
    kp: [100.0, 100.0, 100.0]    # 1/s^2, motion subspace (w_n = 10 rad/s)
    kd: [20.0, 20.0, 20.0]       # 1/s (critically damped)
    force_kp: 0.4                # m/(s^2 N): w = 14-45 rad/s for K = 500-5000 N/m
    force_kd: 30.0               # 1/s
    posture_kp: [25.0]           # 1/s^2 (redundant arms: w_n = 5 rad/s)
    posture_kd: [10.0]           # 1/s
  adaptive:
    kd: [20.0, 40.0, 5.0]        # N m s/rad, N s/m, N m s/rad
    lambda: [5.0, 5.0, 5.0]      # 1/s
    adaptation_gain: [5.0, 2.0, 2.0, 2.0, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05]   # per m, m c, I_o
