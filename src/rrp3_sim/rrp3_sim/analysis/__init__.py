"""Analysis of recorded runs: series from a bag, metrics, theory, figures, the report.

Pure Python (rosbags, numpy, matplotlib); no rclpy. Entry point: `analyze`.
"""
