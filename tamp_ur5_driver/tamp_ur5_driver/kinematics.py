"""The tool between the robot's base frame and the table frame (no ROS here).

RTDE gives the TCP pose [x, y, z, rx, ry, rz] and speed in the base frame; the planner
wants the planar pose (x, y, yaw) and velocity in the table frame, and commands a planar
twist (vx, vy, wz) in the table frame. speedL takes a tool velocity
[vx, vy, vz, wx, wy, wz] in the base frame. While pushing, the TCP's z axis points
straight down at the table (-z of the table) and the TCP stays at the calibrated height:
`speedl_vector` adds small proportional corrections that hold the height, roll and pitch.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .calibration import Calibration
from .geometry import Transform, heading, wrap
from .limits import Twist

DOWN = np.array([0.0, 0.0, -1.0])  #: the TCP z axis while pushing, in the table frame


@dataclass(frozen=True)
class ToolState:
    """The TCP in the table frame."""

    x: float  #: m
    y: float  #: m
    z: float  #: m, height above the table top
    yaw: float  #: rad, heading of the TCP x axis + the calibrated yaw offset
    tilt: float  #: rad, angle of the TCP z axis from straight down
    axis: np.ndarray  #: (3,) the TCP z axis
    velocity: tuple[float, float, float]  #: planar (vx, vy, wz) (m/s, m/s, rad/s)


def tool_state(cal: Calibration, tcp_pose, tcp_speed) -> ToolState:
    """The TCP in the table frame from RTDE's actual_TCP_pose and actual_TCP_speed."""
    table_from_tcp = cal.table_from_base @ Transform.from_ur_pose(tcp_pose)
    r = table_from_tcp.rotation
    axis = r[:, 2]
    tilt = float(np.arctan2(np.linalg.norm(np.cross(axis, DOWN)), axis @ DOWN))
    speed = np.asarray(tcp_speed, dtype=float)
    v = cal.table_from_base.rotate(speed[:3])
    w = cal.table_from_base.rotate(speed[3:6])
    x, y, z = table_from_tcp.translation
    yaw = wrap(heading(r[:, 0]) + cal.tool.yaw_offset)
    return ToolState(float(x), float(y), float(z), yaw, tilt, axis,
                     (float(v[0]), float(v[1]), float(w[2])))


def hold_error(cal: Calibration, tool: ToolState) -> str | None:
    """Why the tool is too far from its pushing pose to move safely, or None."""
    dz = tool.z - cal.tool.height
    if abs(dz) > cal.tool.height_tolerance:
        return (f"tool height {tool.z:.3f} m is {dz:+.3f} m off the calibrated "
                f"{cal.tool.height:.3f} m (tolerance {cal.tool.height_tolerance} m)")
    if tool.tilt > cal.tool.tilt_tolerance:
        return (f"tool tilted {tool.tilt:.3f} rad from straight down "
                f"(tolerance {cal.tool.tilt_tolerance} rad)")
    return None


def _clip_norm(v: np.ndarray, limit: float) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v if n <= limit or n == 0.0 else v * (limit / n)


def speedl_vector(cal: Calibration, twist: Twist, tool: ToolState) -> list[float]:
    """speedL's [vx, vy, vz, wx, wy, wz] (base frame) for a planar twist in the table frame,
    with the corrections holding the TCP height and keeping its z axis straight down."""
    gain, cap = cal.robot.hold_gain, cal.robot.max_hold_speed
    vz = float(np.clip(gain * (cal.tool.height - tool.z), -cap, cap))
    tilt_fix = _clip_norm(gain * np.cross(tool.axis, DOWN), 5 * cap)
    v_table = np.array([twist[0], twist[1], vz])
    w_table = np.array([tilt_fix[0], tilt_fix[1], twist[2]])
    base_from_table = cal.table_from_base.inverse()
    return [*base_from_table.rotate(v_table).tolist(), *base_from_table.rotate(w_table).tolist()]
