"""The sim bridge's parameters: names, defaults, units and validation (no rclpy here).

`parse_params` takes the raw values given on the command line (`--ros-args -p name:=value`
or a params file) and returns a validated `BridgeParams`, or raises `ParamError` naming the
first bad parameter. Unknown names are errors too, so that a typo never goes unnoticed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from tamp_planner.commands import ROS_BUILTIN_PARAMS, ParamError, scene_param
from tamp_planner.config import UNCERTAINTY_LEVELS, PlannerConfig, parse_uncertainty
from tamp_planner.scene import Scene


@dataclass(frozen=True)
class BridgeParams:
    """Validated settings of the sim bridge (metres, radians, seconds)."""

    scene_file: str
    scene: Scene
    seed: int = 0  #: seed of the physics noise and the pose noise
    uncertainty: float = UNCERTAINTY_LEVELS["medium"]  #: noise slope b of Eq. 11
    real_time_factor: float = 1.0  #: simulated seconds per wall second; != 1 -> /clock
    pose_rate_hz: float = 120.0  #: rate of pose and joint-state messages (simulated time)
    pose_noise_std: float = 0.0  #: Gaussian noise on published object x, y (m) and yaw (rad)
    pose_latency_s: float = 0.0  #: delay (simulated s) between capturing and publishing a pose
    watchdog_s: float = 0.1  #: wall time without a command after which it is taken as zero
    max_linear_speed: float = PlannerConfig.max_linear_speed  #: m/s
    max_yaw_rate: float = PlannerConfig.max_yaw_rate  #: rad/s
    max_finger_speed: float = PlannerConfig.max_finger_speed  #: m/s
    workspace_margin: float = 0.1  #: gripper centre kept within the table bounds grown by this

    @property
    def sim_time(self) -> bool:
        """Whether the bridge runs off real time and so publishes /clock."""
        return self.real_time_factor != 1.0


def _number(name: str, value: object, check: Callable[[float], bool], rule: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ParamError(name, f"must be a number {rule}, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or not check(v):
        raise ParamError(name, f"must be a finite number {rule}, got {value!r}")
    return v


def _positive(name: str, value: object) -> float:
    return _number(name, value, lambda v: v > 0.0, "> 0")


def _nonneg(name: str, value: object) -> float:
    return _number(name, value, lambda v: v >= 0.0, ">= 0")


def _seed(name: str, value: object) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ParamError(name, f"must be an integer >= 0, got {value!r}")
    return int(value)


def _uncertainty(name: str, value: object) -> float:
    if isinstance(value, bool):
        raise ParamError(name, f"must be none, low, medium, high or a number >= 0, got {value!r}")
    try:
        return parse_uncertainty(value)  # type: ignore[arg-type]
    except ValueError as exc:
        raise ParamError(name, str(exc)) from None


_CHECKS: dict[str, Callable[[str, object], object]] = {
    "seed": _seed,
    "uncertainty": _uncertainty,
    "real_time_factor": _positive,
    "pose_rate_hz": _positive,
    "pose_noise_std": _nonneg,
    "pose_latency_s": _nonneg,
    "watchdog_s": _positive,
    "max_linear_speed": _positive,
    "max_yaw_rate": _positive,
    "max_finger_speed": _positive,
    "workspace_margin": _nonneg,
}
KNOWN_PARAMS = ("scene_file", *_CHECKS)


def _scene(value: object) -> Scene:
    if value is None:
        raise ParamError("scene_file", "is required (-p scene_file:=path/to/scene.yaml)")
    if not isinstance(value, str) or not value:
        raise ParamError("scene_file", f"must be a path, got {value!r}")
    return scene_param(value)


def parse_params(raw: Mapping[str, object]) -> BridgeParams:
    """Validate raw parameter values (name -> value) and load the scene.

    Raises ParamError for an unknown name, a missing scene_file, a value of the wrong type
    or range, or a scene file that cannot be read or is malformed.
    """
    unknown = sorted(set(raw) - set(KNOWN_PARAMS) - ROS_BUILTIN_PARAMS)
    if unknown:
        raise ParamError(unknown[0], f"unknown parameter (known: {', '.join(KNOWN_PARAMS)})")
    values = {name: check(name, raw[name]) for name, check in _CHECKS.items() if name in raw}
    scene = _scene(raw.get("scene_file"))
    return BridgeParams(scene_file=str(raw["scene_file"]), scene=scene, **values)  # type: ignore[arg-type]
