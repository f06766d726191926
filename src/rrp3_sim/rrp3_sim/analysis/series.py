"""The recorded messages as numpy time series, by their header stamps.

The series do not depend on the bag's log times or on the order topics were
interleaved in: a bag from `ros2 bag record` (log times = wall-clock receive
times, re-sent messages kept) gives the same series as the recorder's.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..bag import BagData, BagError


@dataclass(frozen=True)
class Series:
    """Arrays over one topic's messages; t in s of simulation time."""

    t: np.ndarray
    data: dict

    def __getitem__(self, key: str) -> np.ndarray:
        return self.data[key]

    def __len__(self) -> int:
        return len(self.t)


def _t(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def _by_stamp(bag: BagData, topic: str) -> list:
    """A topic's messages in stamp order, one per stamp (the simulator re-sends
    its first state until a controller answers; the recorder keeps one copy,
    `ros2 bag record` all of them)."""
    seen: dict = {}
    for _, m in bag.topics.get(topic, []):
        seen.setdefault(_t(m), m)
    return [seen[t] for t in sorted(seen)]


def joint_states(bag: BagData) -> Series:
    msgs = _by_stamp(bag, '/joint_states')
    if not msgs:
        raise BagError(f'{bag.path}: no /joint_states messages')
    return Series(np.array([_t(m) for m in msgs]), {
        'q': np.array([m.position for m in msgs]),
        'qd': np.array([m.velocity for m in msgs]),
        'effort': np.array([m.effort for m in msgs])})


def controller_state(bag: BagData) -> Optional[Series]:
    msgs = _by_stamp(bag, '/controller/state')
    if not msgs:
        return None
    vec = lambda v: (v.x, v.y, v.z)  # noqa: E731
    return Series(np.array([_t(m) for m in msgs]), {
        'controller': msgs[0].controller,
        'space': int(msgs[0].space),
        'reference': np.array([m.reference for m in msgs]),
        'measurement': np.array([m.measurement for m in msgs]),
        'error': np.array([m.error for m in msgs]),
        'effort': np.array([m.effort for m in msgs]),
        'force_valid': np.array([m.force_valid for m in msgs]),
        'force_desired': np.array([vec(m.force_desired) for m in msgs]),
        'force_measured': np.array([vec(m.force_measured) for m in msgs]),
        'parameter_estimate': np.array([m.parameter_estimate for m in msgs])})


def wrench(bag: BagData) -> Optional[Series]:
    msgs = _by_stamp(bag, '/ft_sensor/wrench')
    if not msgs:
        return None
    return Series(np.array([_t(m) for m in msgs]), {
        'force': np.array([(m.wrench.force.x, m.wrench.force.y, m.wrench.force.z) for m in msgs])})
