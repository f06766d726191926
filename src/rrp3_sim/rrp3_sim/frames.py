"""The URDF's link frames from a joint state, by the model's forward kinematics (pure, no rclpy).

What the viewer sends Foxglove's 3D panel: one transform per URDF joint,
parent link -> child link (robot_state_publisher's tree: the fixed joints
too), so that the URDF (``rrp3_description.urdf.generate_urdf`` of the same
robot) is drawn where the model puts it. The link poses come from
:meth:`Robot.frames` (base, DH frames 0..n, end-effector, in base_link): the
URDF's ``link0..linkn`` and end-effector link are those DH frames, and each
``<link>_root`` frame (the joint's moving frame, see rrp3_description/urdf.py)
is DH frame i with its constant row undone, T_i · A_i(0)⁻¹.
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from rrp3_description.urdf import FRAME0_LINK, generate_urdf

from rrp3_description.kinematics import quaternion

__all__ = ['Transform', 'UrdfFrames']


@dataclass(frozen=True)
class Transform:
    """The pose of ``child`` in ``parent``: translation [m], rotation as a unit quaternion (x, y, z, w)."""

    parent: str
    child: str
    translation: tuple[float, float, float]
    rotation: tuple[float, float, float, float]


def _matrix(flat12) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = np.reshape(flat12[:9], (3, 3))
    T[:3, 3] = flat12[9:12]
    return T


class UrdfFrames:
    """The URDF of a robot and the transforms of its joints at a joint state.

    ``robot``: an ``rrp3_description.Robot`` (any arm the suite runs).
    ``urdf``: its URDF text (the one source: ``generate_urdf``);
    ``joint_names``: the order :meth:`transforms` takes q in.
    """

    def __init__(self, robot) -> None:
        p = robot.params
        self.robot = robot
        self.urdf = generate_urdf(p)
        self.joint_names = tuple(robot.joint_names)
        self.base_frame = p.base_frame
        # Each URDF link's pose as a function of the FK frames (list index
        # into robot.frames(q), and a constant right factor).
        self._link_pose = {p.base_frame: (0, np.eye(4)), FRAME0_LINK: (1, np.eye(4)),
                           p.ee_frame: (len(p.joints) + 2, np.eye(4))}
        for i, j in enumerate(p.joints, start=1):
            self._link_pose[j.link.name] = (i + 1, np.eye(4))
            self._link_pose[f'{j.link.name}_root'] = (i + 1, np.linalg.inv(_matrix(j.row)))     # DH or URDF
        root = ET.fromstring(self.urdf)
        self.joints = tuple((j.find('parent').get('link'), j.find('child').get('link'))
                            for j in root.findall('joint'))
        unknown = sorted({link for pc in self.joints for link in pc} - set(self._link_pose))
        if unknown:
            raise ValueError(f'URDF links without a model frame: {", ".join(unknown)}')

    def link_poses(self, q: Sequence[float]) -> dict[str, np.ndarray]:
        """Each URDF link's pose (4x4) in the base frame at joint positions q."""
        F = self.robot.frames(np.asarray(q, dtype=float))
        return {name: F[k] @ right for name, (k, right) in self._link_pose.items()}

    def transforms(self, q: Sequence[float]) -> list[Transform]:
        """One transform per URDF joint, parent -> child, at joint positions q (in joint_names order)."""
        poses = self.link_poses(q)
        out = []
        for parent, child in self.joints:
            T = np.linalg.solve(poses[parent], poses[child])
            out.append(Transform(parent, child, tuple(float(x) for x in T[:3, 3]),
                                 quaternion(T.ravel())))
        return out

    def skeleton(self, q: Sequence[float]) -> list[tuple[float, float, float]]:
        """The origins of base, DH frames 0..n and end-effector in the base frame [m]:
        a polyline that draws the arm (the URDF has no visual geometry)."""
        return [tuple(float(x) for x in T[:3, 3]) for T in self.robot.frames(np.asarray(q, dtype=float))]
