"""Units, labels and task axes of a run, from its robot and its scenario (any arm).

A joint's position is in rad (revolute) or m (prismatic), its effort in N m
or N; labels carry the joint's name from the robot. A task-space state has k
components: the position axes the law controls (its ``task_axes``, e.g. "xz"
for a planar arm: 2; default every axis of the base frame), then, on a 6-D
task, three orientation components.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

import numpy as np

AXES = ('x', 'y', 'z')


def joint_units(robot) -> tuple:
    """'rad' or 'm' per joint."""
    return tuple('rad' if r else 'm' for r in robot.model.revolute)


def effort_units(robot) -> tuple:
    """'N m' or 'N' per joint."""
    return tuple('N m' if r else 'N' for r in robot.model.revolute)


def unit_list(units: Sequence[str]) -> str:
    """'[rad, m, rad]': one unit per component, in brackets."""
    return '[' + ', '.join(units) + ']'


def common_unit(units: Sequence[str]) -> str:
    """The unit of a norm over components: theirs when they share one, else 'a or b'."""
    seen = list(dict.fromkeys(units))
    return ' or '.join(seen) if seen else ''


def joint_labels(robot) -> list:
    """Panel labels of the joint positions: 'q1 (joint1) [rad]'."""
    return [f'q{i + 1} ({name}) [{u}]' for i, (name, u) in
            enumerate(zip(robot.joint_names, joint_units(robot)))]


def effort_labels(robot) -> list:
    """Panel labels of the joint efforts: 'tau1 (joint1) [N m]', 'f2 (joint2) [N]'."""
    return [f'{"tau" if u == "N m" else "f"}{i + 1} ({name}) [{u}]' for i, (name, u) in
            enumerate(zip(robot.joint_names, effort_units(robot)))]


def joint_error_labels(robot) -> list:
    return [f'e_q{i + 1} [{u}]' for i, u in enumerate(joint_units(robot))]


@dataclass(frozen=True)
class TaskAxes:
    """The components of a task-space state: ``axes`` the base-frame position axes
    (indices into x, y, z) in order, then ``orientation`` orientation components."""

    axes: tuple
    orientation: int = 0

    @property
    def size(self) -> int:
        return len(self.axes) + self.orientation

    def labels(self, prefix: str = '') -> list:
        out = [f'{prefix}{AXES[a]} [m]' for a in self.axes]
        return out + [f'{prefix}o{i + 1} [rad]' for i in range(self.orientation)]

    def units(self) -> tuple:
        return ('m',) * len(self.axes) + ('rad',) * self.orientation

    def point(self, values: np.ndarray, fill: np.ndarray) -> np.ndarray:
        """(N, 3) base-frame points: the position components of values (N, k) on their
        axes, the other axes from fill (N, 3) (the measured end-effector, say)."""
        values = np.atleast_2d(np.asarray(values, dtype=float))
        out = np.array(np.broadcast_to(fill, (len(values), 3)), dtype=float)
        out[:, list(self.axes)] = values[:, :len(self.axes)]
        return out

    def select(self, x) -> np.ndarray:
        """A 3-D base-frame point's components on these axes."""
        return np.asarray(x, dtype=float)[list(self.axes)]


def parse_axes(text: str) -> tuple:
    """'xz' -> (0, 2); each of x, y, z at most once, in the order written."""
    text = str(text).strip().lower()
    if not text or any(c not in AXES for c in text) or len(set(text)) != len(text):
        raise ValueError(f'task_axes: expected some of x, y, z, each at most once, got {text!r}')
    return tuple(AXES.index(c) for c in text)


def law_axes(controller: Optional[dict]) -> tuple:
    """The base-frame axes a law's task controls: its ``task_axes`` (none or empty: x, y, z)."""
    given = (controller or {}).get('task_axes')
    return parse_axes(given) if given else (0, 1, 2)


def task_axes(controller: Optional[dict], k: int) -> TaskAxes:
    """The components of a k-component task state of a law with these parameters
    (its optional ``task_axes``; none or empty: x, y, z): the law's axes when k is
    their number (then 3 orientation components when k is 3 more); a state of 3
    (or 6) components that is not that is the whole point x, y, z (and orientation)."""
    axes = law_axes(controller)
    if k in (len(axes), len(axes) + 3):
        return TaskAxes(axes, k - len(axes))
    if k in (3, 6):
        return TaskAxes((0, 1, 2), k - 3)
    return TaskAxes(axes[:k], max(0, k - len(axes)))
