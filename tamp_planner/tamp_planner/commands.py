"""Command and parameter checks shared by the execution nodes (sim bridge, UR5 driver).

ROS-free, so the planning core may import it too.
"""

from __future__ import annotations

import math

from .scene import Scene, SceneError, load_scene

#: Parameters that rclpy declares on every node by itself; nodes accept and ignore them.
ROS_BUILTIN_PARAMS = frozenset({"use_sim_time", "start_type_description_service"})


class ParamError(ValueError):
    """A node parameter is unknown, missing or bad; `name` says which."""

    def __init__(self, name: str, problem: str) -> None:
        super().__init__(f"parameter '{name}': {problem}")
        self.name = name


def clamp_planar(vx: float, vy: float, wz: float, max_linear: float, max_yaw: float
                 ) -> tuple[tuple[float, float, float], bool]:
    """Scale (vx, vy) (m/s) down to max_linear keeping its direction and clip the yaw rate
    wz (rad/s) to +-max_yaw. Returns the clamped twist and whether anything changed."""
    speed = math.hypot(vx, vy)
    clamped = speed > max_linear or abs(wz) > max_yaw
    if speed > max_linear:
        vx, vy = vx * max_linear / speed, vy * max_linear / speed
    return (vx, vy, min(max(wz, -max_yaw), max_yaw)), clamped


def scene_param(path: str, name: str = "scene_file") -> Scene:
    """Load the scene a node parameter names; a bad or unreadable file is a ParamError."""
    try:
        return load_scene(path)
    except SceneError as exc:
        raise ParamError(name, f"{path}: {exc}") from None
    except OSError as exc:
        raise ParamError(name, f"cannot read {path}: {exc.strerror or exc}") from None
