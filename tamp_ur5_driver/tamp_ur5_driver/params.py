"""The driver node's parameters: names, validation, and loading the files they name
(no rclpy here).

`parse_params` takes the raw values given on the command line (`--ros-args -p
name:=value`) and returns validated `DriverParams`, or raises `ParamError` naming the first
bad parameter; unknown names are errors too. A bad calibration file is an error of the
parameter calibration_file that names the field.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

from tamp_planner.commands import ROS_BUILTIN_PARAMS, ParamError, scene_param
from tamp_planner.scene import Scene

from .calibration import Calibration, CalibrationError, load_calibration

__all__ = ["DriverParams", "ParamError", "parse_params"]

KNOWN_PARAMS = ("robot_ip", "mocap_server", "scene_file", "calibration_file")


@dataclass(frozen=True)
class DriverParams:
    """Validated settings of the UR5 driver."""

    robot_ip: str  #: the UR controller (RTDE, dashboard, script interface, gripper URCap)
    mocap_server: str  #: the Motive machine streaming NatNet
    scene_file: str
    scene: Scene  #: its objects are the rigid bodies the planner waits for
    calibration_file: str
    calibration: Calibration


def _host(name: str, value: object) -> str:
    if value is None:
        raise ParamError(name, f"is required (-p {name}:=ADDRESS)")
    if not isinstance(value, str) or not value.strip() or " " in value.strip():
        raise ParamError(name, f"must be an address or host name, got {value!r}")
    return value.strip()


def _path(name: str, value: object) -> str:
    if value is None:
        raise ParamError(name, f"is required (-p {name}:=path/to/file.yaml)")
    if not isinstance(value, str) or not value:
        raise ParamError(name, f"must be a path, got {value!r}")
    return value


def _calibration(path: str) -> Calibration:
    try:
        return load_calibration(path)
    except CalibrationError as exc:
        raise ParamError("calibration_file", f"{path}: {exc}") from None
    except OSError as exc:
        raise ParamError("calibration_file",
                         f"cannot read {path}: {exc.strerror or exc}") from None


def parse_params(raw: Mapping[str, object]) -> DriverParams:
    """Validate raw parameter values (name -> value), load the scene and the calibration."""
    unknown = sorted(set(raw) - set(KNOWN_PARAMS) - ROS_BUILTIN_PARAMS)
    if unknown:
        raise ParamError(unknown[0], f"unknown parameter (known: {', '.join(KNOWN_PARAMS)})")
    robot_ip = _host("robot_ip", raw.get("robot_ip"))
    mocap_server = _host("mocap_server", raw.get("mocap_server"))
    scene_file = _path("scene_file", raw.get("scene_file"))
    calibration_file = _path("calibration_file", raw.get("calibration_file"))
    return DriverParams(robot_ip, mocap_server, scene_file, scene_param(scene_file),
                        calibration_file, _calibration(calibration_file))
