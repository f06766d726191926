# Defaults of the recorder node (ros2 run rrp3_sim recorder). The node
# declares its parameters with exactly these values; `recorder --help` and the
# README document them.
/**:
  ros__parameters:
    bag: ""              # output directory; "" = rrp3_<date>_<time>
    storage: mcap        # mcap | sqlite3
    topics: [""]         # [""] = all the suite's topics
    overwrite: false
    stats_file: ""       # JSON with received/written counts; "" = none
    compression: none    # MCAP chunk compression: none | zstd | lz4
    reorder_window: 2.0  # s of log time a message waits for earlier ones (a lagging recorder under load)
