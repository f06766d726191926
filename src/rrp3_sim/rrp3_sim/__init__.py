"""rrp3_sim: the RRP3 plant (pure Python) and the nodes around it.

Library (no rclpy): plant.Plant, wall.Wall, sensor.ForceSensor, processes.
Nodes (rclpy wrappers): nodes.simulator.
"""
from .plant import Plant, PlantDiverged, PlantError, PlantState
from .wall import Wall, WallError

__all__ = ['Plant', 'PlantDiverged', 'PlantError', 'PlantState', 'Wall', 'WallError']
