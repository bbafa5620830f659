"""The driver node's parameters: names, validation, and loading the files they name
(no rclpy here).

`parse_params` takes the raw values given on the command line (`--ros-args -p
name:=value`) and returns validated `DriverParams`, or raises `ParamError` naming the first
bad parameter (the scheme of `tamp_planner.ros.params`); unknown names are errors too. A
bad calibration file is an error of the parameter calibration_file that names the field.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from tamp_planner.ros import params as rp
from tamp_planner.ros.params import REQUIRED, ParamError, param
from tamp_planner.scene import Scene

from .calibration import Calibration, CalibrationError, load_calibration

__all__ = ["NODE_NAME", "DriverParams", "ParamError", "parse_params"]

NODE_NAME = "tamp_ur5_driver"  #: the node's name: its section of a params file


@dataclass(frozen=True)
class DriverParams:
    """Validated settings of the UR5 driver."""

    robot_ip: str = param(REQUIRED, rp.host, "the UR controller (RTDE, dashboard, URCap)",
                          example="192.0.2.10")
    mocap_server: str = param(REQUIRED, rp.host, "the Motive machine streaming NatNet",
                              example="192.0.2.20")
    scene_file: str = param(REQUIRED, rp.path, "its objects are the bodies the planner needs",
                            example="scene.yaml")
    calibration_file: str = param(REQUIRED, rp.path, "the cell's calibration YAML (see "
                                                     "config/calibration.example.yaml)",
                                  example="calibration.yaml")
    scene: Scene = field(default=None)  # type: ignore[assignment]
    calibration: Calibration = field(default=None)  # type: ignore[assignment]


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
    p = rp.parse_params(DriverParams, raw)
    return DriverParams(**{**vars(p), "scene": rp.scene_param(p.scene_file),
                           "calibration": _calibration(p.calibration_file)})
