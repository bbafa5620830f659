"""The gripper's command vector and the command clamp shared by the execution nodes (sim
bridge, UR5 driver).

A control u (NU,) = [vx, vy, yaw_rate, finger_rate] (m/s, m/s, rad/s, m/s): the planar
gripper's velocity command (`tamp_planner.world` builds the actuators it drives). A leaf
module: the task families and the candidates' builders use NU without the world. ROS-free,
so the planning core may import it too. The nodes' parameters: `tamp_planner.ros.params`.
"""

from __future__ import annotations

import math

NU = 4  #: control size: vx, vy, yaw rate, finger rate


def clamp_planar(vx: float, vy: float, wz: float, max_linear: float, max_yaw: float
                 ) -> tuple[tuple[float, float, float], bool]:
    """Scale (vx, vy) (m/s) down to max_linear keeping its direction and clip the yaw rate
    wz (rad/s) to +-max_yaw. Returns the clamped twist and whether anything changed."""
    speed = math.hypot(vx, vy)
    clamped = speed > max_linear or abs(wz) > max_yaw
    if speed > max_linear:
        vx, vy = vx * max_linear / speed, vy * max_linear / speed
    return (vx, vy, min(max(wz, -max_yaw), max_yaw)), clamped
