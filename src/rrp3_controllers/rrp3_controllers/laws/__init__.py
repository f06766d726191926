"""The control laws, by the name the ``controller`` parameter selects.

A new law: a ControlLaw subclass in a module here, added to LAWS below, with
its default gains in config/law_defaults.yaml.
"""
from __future__ import annotations

from .base import JOINT, TASK, ControlLaw, LawOutput, Measurement
from .joint import JointInverseDynamics, JointPDGravity

LAWS: dict[str, type[ControlLaw]] = {
    law.name: law for law in (
        JointPDGravity,
        JointInverseDynamics,
    )
}

__all__ = ['LAWS', 'ControlLaw', 'LawOutput', 'Measurement', 'JOINT', 'TASK',
           'JointPDGravity', 'JointInverseDynamics']
