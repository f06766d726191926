# The parameters of the simulator node (ros2 run rrp3_sim simulator): the one
# place each is defined. The node declares them from this file; `simulator
# --help`, the scenario loader, fast mode and sweeps read it too
# (rrp3_ros.settings; the node's own checks are rrp3_sim.settings).
#
# Format: generate_parameter_library's YAML (as ros2_controllers write it):
# the top key is the node, nested keys are dotted names (wall.enabled); each
# parameter has `type`, `default_value`, `description`, `read_only` and
# `validation`. Every double is also finite.
#
# A params file of the defaults, to copy and edit: `simulator --print-params`.
simulator:
  rate:
    type: double
    default_value: 1000.0
    read_only: true
    description: "Integration rate [Hz]; the step is 1/rate (a whole number of nanoseconds)."
    validation:
      gt<>: [0.0]
  mode:
    type: string
    default_value: realtime
    read_only: true
    description: >-
      realtime (wall-clock paced, zero-order hold) or lockstep (one step per answered
      state, deterministic; a scenario's default).
    validation:
      one_of<>: [[realtime, lockstep]]
  integrator:
    type: string
    default_value: rk4
    read_only: true
    description: "rk4 or semi_implicit_euler (rrp3_sim.plant.INTEGRATORS)."
  initial_positions:
    type: double_array
    default_value: []
    read_only: true
    description: >-
      q at t = 0 [rad | m], one per joint of the robot, inside the joint limits; [] = the
      robot's home (the report arm's: [0.0, -0.15, 0.0]).
  initial_velocities:
    type: double_array
    default_value: []
    read_only: true
    description: "qd at t = 0 [rad/s | m/s], one per joint of the robot; [] = zeros."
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
      The simulated robot: a robot YAML (DH) or a .urdf (a path, or
      package://rrp3_description/urdf/panda.urdf); empty = the packaged robot.yaml.
  check_inertia:
    type: bool
    default_value: true
    read_only: true
    description: >-
      Refuse a robot whose link inertias are physically invalid (not positive definite, or
      breaking the triangle inequality); false accepts a published model as it is (the
      classic Puma 560).
  payload_mass:
    type: double
    default_value: 0.0
    read_only: true
    description: >-
      kg: a point mass at the end-effector origin added to the last link of the robot (a
      payload the controller may not know).
    validation:
      gt_eq<>: [0.0]
  end_time:
    type: double
    default_value: 0.0
    read_only: true
    description: "Sim time [s] at which the simulator stops stepping and exits (0 = run until stopped)."
    validation:
      gt_eq<>: [0.0]
  status_file:
    type: string
    default_value: ""
    read_only: true
    description: >-
      Write how the run ended there at exit (JSON: status ok, diverged or stopped, reason, t_s,
      steps); empty = none. The exit status says it too: 0, or 3 when the integration diverged.
  command_timeout:
    type: double
    default_value: 0.1
    description: >-
      Sim-time seconds without a valid command after which the safe effort is applied
      (realtime mode).
    validation:
      gt<>: [0.0]
  lockstep_timeout:
    type: double
    default_value: 1.0
    description: >-
      Wall seconds the lockstep simulator waits for an answer before it applies the safe
      effort and steps on.
    validation:
      gt<>: [0.0]
  expected_subscribers:
    type: string_array
    default_value: ["/joint_states=1"]
    read_only: true
    description: >-
      Before the first state (both modes), wait until each listed publisher has matched
      this many subscribers: entries TOPIC=N, TOPIC one of /joint_states, /ft_sensor/wrench,
      /ee_pose, /clock ([""] = none; e.g. /joint_states=2 for a controller and a recorder).
      Lockstep also waits for a publisher on /effort_controller/commands. The runner sets it.
  real_time_factor:
    type: double
    default_value: 0.0
    description: "Lockstep pace: 0 = as fast as possible, 1 = real time."
    validation:
      gt_eq<>: [0.0]
  safe_effort:
    type: string
    default_value: gravity_hold
    description: "Effort without a valid command: gravity_hold (g(q) - safe_damping * qd) or zero."
  safe_damping:
    type: double_array
    default_value: []
    description: >-
      Damping of gravity_hold per joint [N m s/rad | N s/m], or one value for every joint;
      empty = the robot's hold damping (robot.yaml's hold_damping, [2.0, 20.0, 0.5] for the
      report arm; else B_ii(home) / 0.2 s).
    validation:
      lower_element_bounds<>: [0.0]
  friction_viscous:
    type: double_array
    default_value: [-1.0]
    description: >-
      Viscous friction per joint [N m s/rad | N s/m], >= 0, one per joint of the robot;
      [-1.0] keeps the robot description's.
  wall:
    enabled:
      type: bool
      default_value: false
      description: "Simulate the elastic wall."
    point:
      type: double_array
      default_value: [0.0, -0.45, 0.15]
      description: "A point of the wall plane [m, base frame]."
      validation:
        fixed_size<>: [3]
    normal:
      type: double_array
      default_value: [0.0, 1.0, 0.0]
      description: "Normal of the plane, out of the wall into the free side; non-zero."
      validation:
        fixed_size<>: [3]
    stiffness:
      type: double
      default_value: 2000.0
      description: "Wall stiffness [N/m]."
      validation:
        gt_eq<>: [0.0]
    damping:
      type: double
      default_value: 20.0
      description: "Wall damping [N s/m]."
      validation:
        gt_eq<>: [0.0]
  ft_sensor:
    noise_std:
      type: double
      default_value: 0.0
      description: "Gaussian noise on each force component [N]."
      validation:
        gt_eq<>: [0.0]
    filter_cutoff:
      type: double
      default_value: 0.0
      description: "First-order low-pass of the F/T reading [Hz]; 0 = off."
      validation:
        gt_eq<>: [0.0]
    seed:
      type: int
      default_value: 0
      description: "Seed of the sensor noise (runs stay reproducible)."
      validation:
        gt_eq<>: [0]
