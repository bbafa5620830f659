"""The command clamp shared by the execution nodes (sim bridge, UR5 driver).

ROS-free, so the planning core may import it too. Their parameters: `tamp_planner.ros.params`.
"""

from __future__ import annotations

import math


def clamp_planar(vx: float, vy: float, wz: float, max_linear: float, max_yaw: float
                 ) -> tuple[tuple[float, float, float], bool]:
    """Scale (vx, vy) (m/s) down to max_linear keeping its direction and clip the yaw rate
    wz (rad/s) to +-max_yaw. Returns the clamped twist and whether anything changed."""
    speed = math.hypot(vx, vy)
    clamped = speed > max_linear or abs(wz) > max_yaw
    if speed > max_linear:
        vx, vy = vx * max_linear / speed, vy * max_linear / speed
    return (vx, vy, min(max(wz, -max_yaw), max_yaw)), clamped
