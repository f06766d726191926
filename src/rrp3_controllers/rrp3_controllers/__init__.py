"""rrp3_controllers: control laws for the RRP3 arm (pure) and the controller node.

Library (no rclpy): laws (LAWS, ControlLaw, Measurement, LawOutput),
trajectory (Constant, Quintic), validation. Node: node.ControllerNode.
"""
from .laws import LAWS, ControlLaw, LawOutput, Measurement

__all__ = ['LAWS', 'ControlLaw', 'LawOutput', 'Measurement']
