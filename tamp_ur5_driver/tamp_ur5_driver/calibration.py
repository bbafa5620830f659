"""The cell's calibration: one YAML file, validated on load (no ROS here).

It holds the robot base's and the motion-capture frame's poses in the table frame, the
tool's height and yaw offset, the safety limits the driver enforces on every command, and
the gripper, motion-capture and robot settings. `load_calibration` raises
CalibrationError naming the first bad field ("limits.max_linear_speed"); unknown fields
are errors too, so that a typo never goes unnoticed. A file that cannot be read or is no
YAML (random bytes, a syntax error, nesting too deep) is a CalibrationError too, saying
what is wrong with the file. Every message is one line. See
config/calibration.example.yaml for every field with its unit.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from tamp_planner.yamlfile import (
    YamlFileError,
    key_name,
    one_line,
    read_yaml,
    short_repr,
    type_name,
)

from .geometry import Transform


class CalibrationError(ValueError):
    """A calibration field is missing, unknown or out of range; `field` says which ("" when
    the file as a whole is bad: the message is then the problem alone). One line."""

    def __init__(self, field: str, problem: str) -> None:
        super().__init__(one_line(f"field '{field}': {problem}" if field else problem))
        self.field = field


@dataclass(frozen=True)
class ToolCalibration:
    """The tool centre point (TCP) while pushing."""

    height: float  #: m, TCP height above the table top
    yaw_offset: float = 0.0  #: rad, planar yaw = heading of the TCP x axis + yaw_offset
    height_tolerance: float = 0.02  #: m, a larger height error is a fault: no motion
    tilt_tolerance: float = 0.1  #: rad, a larger tilt of the TCP z axis from straight down


@dataclass(frozen=True)
class Limits:
    """Safety limits, enforced by the driver on every command whoever sent it."""

    max_linear_speed: float  #: m/s, tool speed in the table plane
    max_angular_speed: float  #: rad/s, yaw rate
    max_linear_acceleration: float  #: m/s^2, change of the commanded planar velocity
    max_angular_acceleration: float  #: rad/s^2, change of the commanded yaw rate
    workspace: tuple[float, float, float, float]  #: (xmin, xmax, ymin, ymax), m, table frame
    max_finger_speed: float  #: m/s per finger
    stop_deceleration: float = 2.0  #: m/s^2 of speedStop (silence, error, shutdown)


@dataclass(frozen=True)
class GripperCalibration:
    """Robotiq 2F gripper through its URCap socket on the robot controller."""

    enabled: bool = True
    port: int = 63352
    max_opening: float = 0.0425  #: m per finger at POS 0 (2F-85: 85 mm stroke)
    speed_range: tuple[float, float] = (0.01, 0.075)  #: m/s per finger at SPE 0 and 255
    force: int = 100  #: FOR register, 0-255
    rate_hz: float = 25.0  #: position polling and command rate


@dataclass(frozen=True)
class MocapCalibration:
    """OptiTrack Motive through NatNet in unicast mode."""

    command_port: int = 1510
    local_address: str = ""  #: this machine's address towards Motive; "" = found by route
    timeout: float = 0.5  #: s without a frame: motion capture is lost
    bodies: tuple[str, ...] = ()  #: Motive names to publish; empty = every rigid body


@dataclass(frozen=True)
class RobotCalibration:
    """UR controller settings."""

    control_rate_hz: float = 125.0  #: controller rate: 125 Hz on a CB3, 500 on an e-Series
    watchdog_hz: float = 10.0  #: RTDE watchdog: the robot stops without an update this often
    hold_gain: float = 2.0  #: 1/s, proportional gain holding the TCP height and tilt
    max_hold_speed: float = 0.02  #: m/s (and rad/s x 5) of those corrections


@dataclass(frozen=True)
class Calibration:
    """Everything the driver needs to know about the cell."""

    table_from_base: Transform  #: the robot base frame's pose in the table frame
    table_from_mocap: Transform  #: Motive's world frame's pose in the table frame
    tool: ToolCalibration
    limits: Limits
    gripper: GripperCalibration
    mocap: MocapCalibration
    robot: RobotCalibration


# --- field checks -----------------------------------------------------------------------
Check = Callable[[str, object], object]


def _number(rule: str, ok: Callable[[float], bool]) -> Check:
    def check(field: str, value: object) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise CalibrationError(field, f"must be a number {rule}, got {short_repr(value)}")
        try:
            number = float(value)
        except OverflowError:  # an integer beyond float
            number = math.inf
        if not math.isfinite(number) or not ok(number):
            raise CalibrationError(field, f"must be a finite number {rule}, got "
                                   f"{short_repr(value)}")
        return number
    return check


FINITE = _number("", lambda v: True)
POSITIVE = _number("> 0", lambda v: v > 0)
NONNEG = _number(">= 0", lambda v: v >= 0)


def _integer(lo: int, hi: int) -> Check:
    def check(field: str, value: object) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
            raise CalibrationError(field, f"must be an integer in {lo}..{hi}, got "
                                   f"{short_repr(value)}")
        return value
    return check


def _vector(n: int, item: Check = FINITE) -> Check:
    def check(field: str, value: object) -> tuple:
        if not isinstance(value, (list, tuple)) or len(value) != n:
            raise CalibrationError(field, f"must be a list of {n} numbers, got "
                                   f"{short_repr(value)}")
        return tuple(item(f"{field}[{i}]", v) for i, v in enumerate(value))
    return check


def _interval(item: Check = FINITE) -> Check:
    def check(field: str, value: object) -> tuple[float, float]:
        lo, hi = _vector(2, item)(field, value)
        if not lo < hi:
            raise CalibrationError(field, f"must be [min, max] with min < max, got "
                                   f"{short_repr(value)}")
        return lo, hi
    return check


def _boolean(field: str, value: object) -> bool:
    if not isinstance(value, bool):
        raise CalibrationError(field, f"must be true or false, got {short_repr(value)}")
    return value


def _string(field: str, value: object) -> str:
    if not isinstance(value, str):
        raise CalibrationError(field, f"must be a string, got {short_repr(value)}")
    return value


def _names(field: str, value: object) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(isinstance(v, str) and v for v in value):
        raise CalibrationError(field, f"must be a list of rigid body names, got "
                               f"{short_repr(value)}")
    return tuple(value)


def _section(raw: Mapping, name: str, checks: Mapping[str, Check], required: set[str]
             ) -> dict[str, object]:
    """Validate one mapping of the file: the checked values of its fields by name."""
    body = raw.get(name, {} if not required else None)
    if not isinstance(body, Mapping):
        raise CalibrationError(name, "is required (a mapping)" if body is None
                               else f"must be a mapping, got {type_name(body)}")
    unknown = sorted(set(body) - set(checks), key=str)
    if unknown:
        raise CalibrationError(f"{name}.{key_name(unknown[0])}",
                               f"unknown field (known: {', '.join(checks)})")
    missing = sorted(required - set(body))
    if missing:
        raise CalibrationError(f"{name}.{missing[0]}", "is required")
    return {key: checks[key](f"{name}.{key}", value) for key, value in body.items()}


def _workspace(field: str, value: object) -> tuple[float, float, float, float]:
    if not isinstance(value, Mapping) or set(value) != {"x", "y"}:
        raise CalibrationError(field, "must be {x: [min, max], y: [min, max]}, got "
                               f"{short_repr(value)}")
    x = _interval()(f"{field}.x", value["x"])
    y = _interval()(f"{field}.y", value["y"])
    return (*x, *y)


def _transform(raw: Mapping, name: str) -> Transform:
    values = _section(raw, name, {"xyz": _vector(3), "rpy": _vector(3)}, {"xyz", "rpy"})
    return Transform.from_xyz_rpy(values["xyz"], values["rpy"])


_TOOL = {"height": FINITE, "yaw_offset": FINITE, "height_tolerance": POSITIVE,
         "tilt_tolerance": POSITIVE}
_LIMITS = {"max_linear_speed": POSITIVE, "max_angular_speed": POSITIVE,
           "max_linear_acceleration": POSITIVE, "max_angular_acceleration": POSITIVE,
           "workspace": _workspace, "max_finger_speed": POSITIVE, "stop_deceleration": POSITIVE}
_GRIPPER = {"enabled": _boolean, "port": _integer(1, 65535), "max_opening": POSITIVE,
            "speed_range": _interval(POSITIVE), "force": _integer(0, 255), "rate_hz": POSITIVE}
_MOCAP = {"command_port": _integer(1, 65535), "local_address": _string, "timeout": POSITIVE,
          "bodies": _names}
_ROBOT = {"control_rate_hz": POSITIVE, "watchdog_hz": POSITIVE, "hold_gain": NONNEG,
          "max_hold_speed": NONNEG}
_TOP = ("base_in_table", "mocap_in_table", "tool", "limits", "gripper", "mocap", "robot")


def parse_calibration(raw: object) -> Calibration:
    """Validate a parsed YAML document; raises CalibrationError naming the bad field."""
    if not isinstance(raw, Mapping):
        raise CalibrationError("", f"must be a mapping of sections ({', '.join(_TOP)}), got "
                               f"{type_name(raw)}")
    unknown = sorted(set(raw) - set(_TOP), key=str)
    if unknown:
        raise CalibrationError(key_name(unknown[0]), f"unknown section (known: {', '.join(_TOP)})")
    limits_required = set(_LIMITS) - {"stop_deceleration"}
    return Calibration(
        table_from_base=_transform(raw, "base_in_table"),
        table_from_mocap=_transform(raw, "mocap_in_table"),
        tool=ToolCalibration(**_section(raw, "tool", _TOOL, {"height"})),
        limits=Limits(**_section(raw, "limits", _LIMITS, limits_required)),
        gripper=GripperCalibration(**_section(raw, "gripper", _GRIPPER, set())),
        mocap=MocapCalibration(**_section(raw, "mocap", _MOCAP, set())),
        robot=RobotCalibration(**_section(raw, "robot", _ROBOT, set())),
    )


_OPTIONAL = {"gripper": (GripperCalibration, _GRIPPER), "mocap": (MocapCalibration, _MOCAP),
             "robot": (RobotCalibration, _ROBOT)}


def optional_section(raw: object, name: str
                     ) -> GripperCalibration | MocapCalibration | RobotCalibration:
    """One optional section (gripper, mocap or robot) of a parsed file on its own: its
    settings (the defaults where it is absent), or CalibrationError naming its bad field.
    The preflight check reaches the cell with these even when another section is bad."""
    if not isinstance(raw, Mapping):
        raise CalibrationError("", f"must be a mapping of sections, got {type_name(raw)}")
    kind, checks = _OPTIONAL[name]
    return kind(**_section(raw, name, checks, set()))


def load_calibration(path: str) -> Calibration:
    """Read and validate a calibration file. Every failure is a CalibrationError with a
    one-line message: a bad field, or a file that cannot be read or is no YAML."""
    try:
        raw = read_yaml(path)
    except YamlFileError as exc:
        raise CalibrationError("", str(exc)) from None
    return parse_calibration(raw)
