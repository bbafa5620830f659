"""Typed node parameters: one dataclass scheme for every node of the stack (no rclpy here).

A node's parameters are a frozen dataclass whose fields are made with `param(...)` (a
default, or REQUIRED, and an optional check that converts and validates the raw value)
and, where the node takes planner settings, one `settings(...)` field that collects the
settings of `tamp_planner.config` by their flat names (`dt`, `weights.w_edge`,
`physics.timestep`, ...). Other fields (what a node derives, such as the loaded scene)
are not parameters. `parse_params(Schema, raw)` turns the raw values given on the
command line (`--ros-args -p name:=value`) into a validated instance, or raises
`ParamError` naming the first bad parameter. Unknown names are errors, so that a typo
never goes unnoticed.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from collections.abc import Callable, Mapping
from typing import Any, TypeVar

from ..config import PlannerConfig, flat_settings, parse_uncertainty
from ..scene import Scene, SceneError, load_scene

#: Parameters that rclpy declares on every node by itself; nodes accept and ignore them.
ROS_BUILTIN_PARAMS = frozenset({"use_sim_time", "start_type_description_service"})
#: Planner settings whose None has no ROS parameter value: 0 stands for it (every core,
#: noise on every object).
NONE_AS_ZERO: dict[str, object] = {"nthread": 0, "physics.noise_reach": 0.0}

T = TypeVar("T")
Check = Callable[[object], object]


class ParamError(ValueError):
    """A node parameter is unknown, missing or bad; `name` says which."""

    def __init__(self, name: str, problem: str) -> None:
        super().__init__(f"parameter '{name}': {problem}")
        self.name = name


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED: Any = _Required()  #: the default of a parameter that must be given


def param(default: object = REQUIRED, check: Check | None = None, doc: str = "",
          example: object = None) -> Any:
    """A parameter field: its default (REQUIRED: none), a check that converts the raw value
    or raises ValueError with the problem (default: the field's type), a note, and how a
    parameter file writes it (`params_example`): for a REQUIRED one an example value, for
    a default that is no plain value (a loaded preset) the raw value that gives it."""
    return dataclasses.field(default=None if default is REQUIRED else default,
                             metadata={"required": default is REQUIRED, "check": check,
                                       "doc": doc, "example": example})


def settings(prefix: str = "", defaults: Mapping[str, object] | None = None) -> Any:
    """The field that collects planner settings (flat name -> value) whose names start with
    `prefix` ('' every setting, 'physics.' the physics only). defaults: the node's own
    defaults of some of them, over the scene task's (`node_defaults`)."""
    return dataclasses.field(default_factory=dict, metadata={"settings": prefix,
                                                             "defaults": dict(defaults or {})})


def node_defaults(schema: type) -> dict[str, object]:
    """The planner settings whose default is the node's own rather than the task's (flat
    name -> value; `settings(defaults=...)`), {} for none."""
    group = [f for f in dataclasses.fields(schema) if "settings" in f.metadata]
    return dict(group[0].metadata["defaults"]) if group else {}


# --- checks ---------------------------------------------------------------------------------
def _typed(kind: type, value: object) -> object:
    """value as `kind` (str, int, float, bool); an int is a float too; ValueError otherwise."""
    if kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"must be a number, got {value!r}")
        if not math.isfinite(value):
            raise ValueError(f"must be a finite number, got {value!r}")
        return float(value)
    if kind is int and (isinstance(value, bool) or not isinstance(value, int)):
        raise ValueError(f"must be an integer, got {value!r}")
    if kind in (str, bool) and type(value) is not kind:
        raise ValueError(f"must be a {kind.__name__}, got {value!r}")
    return value


def number(rule: Callable[[float], bool], text: str) -> Check:
    """A check: a finite number for which rule(v) holds; `text` says the rule ('> 0')."""
    def check(value: object) -> float:
        try:
            v = _typed(float, value)
        except ValueError:
            raise ValueError(f"must be a finite number {text}, got {value!r}") from None
        if not rule(v):  # type: ignore[arg-type]
            raise ValueError(f"must be a finite number {text}, got {value!r}")
        return v  # type: ignore[return-value]
    return check


positive = number(lambda v: v > 0.0, "> 0")
nonneg = number(lambda v: v >= 0.0, ">= 0")


def at_least(low: float) -> Check:
    """A check: a finite number >= low."""
    return number(lambda v: v >= low, f">= {low:g}")


def seed(value: object) -> int:
    """A check: an integer >= 0."""
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise ValueError(f"must be an integer >= 0, got {value!r}")
    return int(value)


def one_of(*choices: str) -> Check:
    """A check: one of the given strings."""
    def check(value: object) -> str:
        if value not in choices:
            raise ValueError(f"must be one of {', '.join(choices)}, got {value!r}")
        return str(value)
    return check


def uncertainty(value: object) -> float:
    """A check: a level name (none, low, medium, high) or a slope b >= 0."""
    if isinstance(value, bool):
        raise ValueError(f"must be none, low, medium, high or a number >= 0, got {value!r}")
    return parse_uncertainty(value)  # type: ignore[arg-type]


def path(value: object) -> str:
    """A check: a non-empty path."""
    if not isinstance(value, str) or not value:
        raise ValueError(f"must be a path, got {value!r}")
    return value


def host(value: object) -> str:
    """A check: an address or host name."""
    if not isinstance(value, str) or not value.strip() or " " in value.strip():
        raise ValueError(f"must be an address or host name, got {value!r}")
    return value.strip()


# --- the parser -----------------------------------------------------------------------------
def _setting(name: str, value: object, default: object) -> object:
    """A planner setting's raw value in the type of its default (0 for None, see
    NONE_AS_ZERO), back to None where 0 stands for it."""
    if name in NONE_AS_ZERO:
        value = _typed(type(NONE_AS_ZERO[name]), value)
        return value or None
    return _typed(type(default), value)


def parse_params(schema: type[T], raw: Mapping[str, object]) -> T:
    """Validate raw parameter values (name -> value) into `schema`. Raises ParamError for
    an unknown name, a missing required one, or a value of the wrong type or range."""
    fields = dataclasses.fields(schema)  # type: ignore[arg-type]
    hints = typing.get_type_hints(schema)
    plain = [f for f in fields if "required" in f.metadata]  # fields made by param()
    group = next((f for f in fields if "settings" in f.metadata), None)
    known_settings = {} if group is None else {
        k: v for k, v in flat_settings(PlannerConfig()).items()
        if k.startswith(group.metadata["settings"])}
    names = {f.name for f in plain}
    unknown = sorted(set(raw) - names - set(known_settings) - ROS_BUILTIN_PARAMS)
    if unknown:
        prefix = "" if group is None else group.metadata["settings"]
        extra = "" if group is None else (
            f", and the planner settings {prefix + '* ' if prefix else ''}of tamp_planner.config")
        raise ParamError(unknown[0], f"unknown parameter (known: {', '.join(sorted(names))}"
                                     f"{extra})")
    values: dict[str, object] = {}
    for f in plain:
        if f.name not in raw:
            if f.metadata["required"]:
                raise ParamError(f.name, f"is required (-p {f.name}:=...)")
            continue
        check = f.metadata["check"] or (lambda v, kind=hints[f.name]: _typed(kind, v))
        try:
            values[f.name] = check(raw[f.name])
        except ValueError as exc:
            raise ParamError(f.name, str(exc)) from None
    if group is not None:
        chosen = {}
        for name in sorted(set(raw) & set(known_settings)):
            try:
                chosen[name] = _setting(name, raw[name], known_settings[name])
            except ValueError as exc:
                raise ParamError(name, str(exc)) from None
        values[group.name] = chosen
    return schema(**values)


def planner_config(base: Callable[..., PlannerConfig], overrides: Mapping[str, object]
                   ) -> PlannerConfig:
    """base(**overrides) (a task's `config`), a bad combination as a ParamError naming
    the setting."""
    try:
        return base(**overrides)
    except (ValueError, TypeError) as exc:
        named = [k for k in overrides if k in str(exc)] or ["settings"]
        raise ParamError(named[0], str(exc)) from None


def scene_param(value: str, name: str = "scene_file") -> Scene:
    """Load the scene a node parameter names; a bad or unreadable file is a ParamError."""
    try:
        return load_scene(value)
    except SceneError as exc:
        raise ParamError(name, f"{value}: {exc}") from None
    except OSError as exc:
        raise ParamError(name, f"cannot read {value}: {exc.strerror or exc}") from None


__all__ = ["NONE_AS_ZERO", "REQUIRED", "ROS_BUILTIN_PARAMS", "ParamError", "at_least", "host",
           "node_defaults", "nonneg", "one_of", "param", "parse_params", "path",
           "planner_config", "positive", "scene_param", "seed", "settings", "uncertainty"]
