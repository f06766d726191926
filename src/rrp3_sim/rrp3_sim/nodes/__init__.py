"""The ROS 2 nodes of rrp3_sim: thin wrappers around the library."""
