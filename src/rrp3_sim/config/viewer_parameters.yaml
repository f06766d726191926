# The parameters of the viewer node (ros2 run rrp3_sim viewer): a Foxglove
# WebSocket server for a running suite; the one place each is defined. The
# node declares them from this file; `viewer --help` and the README ("Live
# view") read it too (rrp3_ros.settings; the node's own checks are
# rrp3_sim.nodes.viewer.cross_check).
#
# Format: generate_parameter_library's YAML (as ros2_controllers write it):
# each parameter has `type`, `default_value`, `description`, `read_only` and
# `validation`. Every double is also finite.
#
# A params file of the defaults, to copy and edit: `viewer --print-params`.
viewer:
  host:
    type: string
    default_value: 127.0.0.1
    read_only: true
    description: "Address the WebSocket server binds to (127.0.0.1: this machine only)."
    validation:
      not_empty<>: []
  port:
    type: int
    default_value: 8765
    read_only: true
    description: "TCP port, 1..65535; 0 = any free port (the log says which)."
    validation:
      bounds<>: [0, 65535]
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
      Robot YAML or .urdf of the simulated arm (the simulator's parameter of the same name); empty = the
      packaged robot.yaml. Gives the URDF and the link frames.
  check_inertia:
    type: bool
    default_value: true
    read_only: true
    description: >-
      Refuse a robot whose link inertias are physically invalid; false accepts a published
      model as it is (the simulator's parameter of the same name).
  parameter_nodes:
    type: string_array
    default_value: [simulator, controller]
    read_only: true
    description: "Nodes whose parameters Foxglove lists and sets (as /NODE.PARAM)."
  frames_rate:
    type: double
    default_value: 50.0
    read_only: true
    description: "Hz (wall), > 0: the link frames and the arm drawing at most this often."
    validation:
      gt<>: [0.0]
