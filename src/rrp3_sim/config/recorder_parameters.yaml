# The parameters of the recorder node (ros2 run rrp3_sim recorder): the one
# place each is defined. The node declares them from this file; `recorder
# --help`, the scenario loader and fast mode read it too (rrp3_ros.settings;
# the node's own checks are rrp3_sim.settings).
#
# Format: generate_parameter_library's YAML (as ros2_controllers write it):
# each parameter has `type`, `default_value`, `description`, `read_only` and
# `validation`. Every double is also finite.
#
# A params file of the defaults, to copy and edit: `recorder --print-params`.
recorder:
  bag:
    type: string
    default_value: ""
    read_only: true
    description: "Output bag directory; empty = rrp3_<date>_<time> in the working directory."
  storage:
    type: string
    default_value: mcap
    read_only: true
    description: "mcap or sqlite3 (rrp3_sim.bag.STORAGES)."
  topics:
    type: string_array
    default_value: [""]
    read_only: true
    description: "Topics to record (absolute, or relative to the recorder's namespace); [\"\"] = all the suite's topics in its namespace (rrp3_ros.interfaces.SUITE_TYPES)."
  overwrite:
    type: bool
    default_value: false
    read_only: true
    description: "Replace an existing bag at that path."
  stats_file:
    type: string
    default_value: ""
    read_only: true
    description: "Also write the received/written counts as JSON here (empty = no)."
  compression:
    type: string
    default_value: none
    read_only: true
    description: "MCAP chunk compression: none, zstd or lz4 (mcap storage only; rrp3_sim.bag.COMPRESSIONS)."
  reorder_window:
    type: double
    default_value: 2.0
    read_only: true
    description: >-
      s of log time a message waits for earlier ones of other topics, so that log times
      are non-decreasing in the file.
    validation:
      bounds<>: [0.0, 60.0]
