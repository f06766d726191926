"""Fixtures of the closed-loop law tests: the robot, the laws' default
parameters and an in-process closed loop (rrp3_sim.plant.Plant + a law, no DDS).

The project runs pytest with --import-mode=importlib, so the helpers are
handed to the tests as fixtures (test modules cannot import conftest).
"""
from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
import pytest

from rrp3_controllers.laws import Measurement
from rrp3_description import load_robot
from rrp3_controllers.testing import defaults, robot  # noqa: F401 - fixtures
from rrp3_controllers.trajectory import Constant
from rrp3_sim.plant import Plant
from rrp3_sim.settings import for_robot, simulator_schema, simulator_settings
from rrp3_sim.wall import Wall

#: The simulator's default initial state (its schema's initial_positions, [] =
#: the packaged robot's home, as the simulator resolves it) and wall.
_SIM = simulator_schema().defaults()
Q0 = for_robot(simulator_settings({}), load_robot()).q0
WALL_POINT = np.array(_SIM['wall.point'])
WALL_NORMAL = np.array(_SIM['wall.normal'])


@dataclass
class Run:
    """The record of a closed-loop run, one row per step (t, q, x_e, error, f, u)."""

    t: np.ndarray
    q: np.ndarray
    x: np.ndarray
    error: np.ndarray
    force: np.ndarray       #: N, the wall's force on the end-effector (sensor convention)
    effort: np.ndarray
    law: object

    def after(self, t0: float) -> 'Run':
        k = self.t >= t0
        return Run(self.t[k], self.q[k], self.x[k], self.error[k], self.force[k],
                   self.effort[k], self.law)


def wall_of(stiffness: float, damping: float = 20.0, point=WALL_POINT, normal=WALL_NORMAL):
    return Wall(tuple(point), tuple(normal), float(stiffness), float(damping))


@pytest.fixture(scope='session')
def simulate(robot):
    """simulate(law, T, wall=None, q0=Q0, target=None, on_step=None, plant_robot=None) -> Run.

    Steps the plant at 1 kHz (RK4) with the law in the loop, as the lockstep
    simulator does: the law sees the state and the contact force of step k,
    its effort is held over step k -> k + 1. plant_robot: the plant's model
    when it differs from the law's (default: the packaged robot).
    """
    def run(law, T: float, wall=None, q0=Q0, target=None, on_step=None, plant_robot=None) -> Run:
        if target is not None:
            law.set_reference(Constant(np.asarray(target, dtype=float)))
        plant = Plant(plant_robot or robot, wall=wall, q0=q0)
        n = int(round(T / plant.h))
        rows = []
        for k in range(n + 1):
            f = plant.contact_force.copy()
            if on_step is not None:
                on_step(plant.t, law)
            out = law.compute(Measurement(plant.t, plant.q.copy(), plant.qd.copy(),
                                          f if law.needs_force else None))
            rows.append((plant.t, plant.q.copy(), out.measurement, out.error, f, out.effort))
            if k < n:
                plant.step(out.effort)
        cols = [np.array([r[i] for r in rows]) for i in range(6)]
        return Run(*cols, law)
    return run


@pytest.fixture(scope='session')
def wall():
    return SimpleNamespace(of=wall_of, point=WALL_POINT, normal=WALL_NORMAL, q0=Q0)
