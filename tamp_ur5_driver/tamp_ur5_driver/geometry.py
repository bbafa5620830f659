"""Rigid transforms between the cell's frames (no ROS here).

Frames: `table` (origin at the table top's centre, z up), `base` (the UR5 base frame that
RTDE poses and speedL velocities are given in), `mocap` (Motive's world frame) and `tcp`
(the tool centre point). A `Transform` named a_from_b maps coordinates in frame b to
frame a: p_a = R p_b + t. Metres and radians throughout; UR poses are
[x, y, z, rx, ry, rz] with a rotation vector; quaternions are (x, y, z, w) as in ROS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Rotation of fixed-axis roll (x), then pitch (y), then yaw (z): Rz @ Ry @ Rx."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch),
                              math.sin(pitch), math.cos(yaw), math.sin(yaw))
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def rotvec_matrix(r) -> np.ndarray:
    """Rotation matrix of a rotation vector (axis times angle, rad), Rodrigues' formula."""
    r = np.asarray(r, dtype=float)
    angle = float(np.linalg.norm(r))
    if angle < 1e-12:
        return np.eye(3)
    k = r / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * (kx @ kx)


def quat_matrix(q) -> np.ndarray:
    """Rotation matrix of a quaternion (x, y, z, w); it need not be normalised."""
    x, y, z, w = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def matrix_quat(m: np.ndarray) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w), w >= 0, of a rotation matrix (Shepperd's method)."""
    tr = float(np.trace(m))
    i = int(np.argmax([tr, m[0, 0], m[1, 1], m[2, 2]]))
    if i == 0:
        s = 2 * math.sqrt(1 + tr)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4]
    else:
        a, b, c = i - 1, i % 3, (i + 1) % 3
        s = 2 * math.sqrt(max(0.0, 1 + m[a, a] - m[b, b] - m[c, c]))
        q = [0.0, 0.0, 0.0, (m[c, b] - m[b, c]) / s]
        q[a], q[b], q[c] = s / 4, (m[b, a] + m[a, b]) / s, (m[c, a] + m[a, c]) / s
    if q[3] < 0:
        q = [-v for v in q]
    return q[0], q[1], q[2], q[3]


def heading(v) -> float:
    """Heading (rad) of a vector's projection on the x-y plane."""
    return math.atan2(float(v[1]), float(v[0]))


def wrap(angle: float) -> float:
    """An angle wrapped to [-pi, pi)."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


@dataclass(frozen=True)
class Transform:
    """p_a = rotation @ p_b + translation: frame b's pose in frame a."""

    rotation: np.ndarray  #: (3, 3) orthonormal, det +1
    translation: np.ndarray  #: (3,) m

    @classmethod
    def from_xyz_rpy(cls, xyz, rpy) -> Transform:
        """From a translation (m) and fixed-axis roll-pitch-yaw (rad)."""
        return cls(rpy_matrix(*rpy), np.asarray(xyz, dtype=float))

    @classmethod
    def from_ur_pose(cls, pose) -> Transform:
        """From a UR pose [x, y, z, rx, ry, rz] (m, rotation vector)."""
        return cls(rotvec_matrix(pose[3:6]), np.asarray(pose[:3], dtype=float))

    @classmethod
    def from_quat(cls, position, quat) -> Transform:
        """From a position (m) and a quaternion (x, y, z, w)."""
        return cls(quat_matrix(quat), np.asarray(position, dtype=float))

    def inverse(self) -> Transform:
        """b_from_a of this a_from_b."""
        rt = self.rotation.T
        return Transform(rt, -rt @ self.translation)

    def __matmul__(self, other: Transform) -> Transform:
        """a_from_c = a_from_b @ b_from_c."""
        return Transform(self.rotation @ other.rotation,
                         self.rotation @ other.translation + self.translation)

    def rotate(self, vector) -> np.ndarray:
        """A free vector (velocity, axis) given in frame b, in frame a."""
        return self.rotation @ np.asarray(vector, dtype=float)

    def quat(self) -> tuple[float, float, float, float]:
        """The rotation as a quaternion (x, y, z, w)."""
        return matrix_quat(self.rotation)
