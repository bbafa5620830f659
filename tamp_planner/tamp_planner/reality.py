"""Realities: how an execution world differs from the planner's model of it.

A reality is data (a small YAML file, validated on load, or a named preset). It describes
only the execution side: scale ranges for each object's friction and mass, a size error, a
centre-of-mass offset, the table's friction, the true noise slope b of the execution world,
motion-capture noise and latency, and command latency. Each episode draws its own cell
from these ranges (`draw`, seeded by the episode's `cell` stream), so a sweep covers a
spread of cells rather than one lucky one. The planner is never told the reality.

YAML (every field optional; ranges are [low, high]; units m, s, rad)::

    name: lab
    friction_scale: [0.67, 1.33]   # each object's friction times U(low, high)
    mass_scale: [0.67, 1.33]       # each object's mass times U(low, high)
    size_error_m: 0.003            # each half-extent plus U(-e, e)
    com_offset_m: 0.01             # centre of mass moved in the plane, uniform in a disc
    table_friction_scale: [1.0, 1.0]
    b: 0.1                         # the execution world's noise slope; null: the planner's
    mocap_noise_m: 0.002           # std of observed x, y
    mocap_noise_rad: 0.01          # std of observed yaw
    mocap_latency_s: 0.01          # observations arrive this late
    command_latency_s: 0.03        # commands act this late
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .config import PhysicsConfig
from .scene import ObjectSpec, Scene


class RealityError(ValueError):
    """A reality file or preset name is bad; the message starts with the field."""

    def __init__(self, field_path: str, problem: str) -> None:
        super().__init__(f"{field_path}: {problem}")
        self.field = field_path


@dataclass(frozen=True)
class Reality:
    """The ranges an execution world's errors are drawn from (see the module docstring)."""

    name: str = "exact"
    friction_scale: tuple[float, float] = (1.0, 1.0)
    mass_scale: tuple[float, float] = (1.0, 1.0)
    size_error_m: float = 0.0
    com_offset_m: float = 0.0
    table_friction_scale: tuple[float, float] = (1.0, 1.0)
    b: float | None = None
    mocap_noise_m: float = 0.0
    mocap_noise_rad: float = 0.0
    mocap_latency_s: float = 0.0
    command_latency_s: float = 0.0

    @property
    def exact(self) -> bool:
        """The execution world is the planner's model (no error of any kind)."""
        return dataclasses.replace(self, name="exact") == Reality()

    def to_dict(self) -> dict[str, Any]:
        """Plain dict for YAML and JSON."""
        return {k: list(v) if isinstance(v, tuple) else v
                for k, v in dataclasses.asdict(self).items()}


#: Named presets, each value with where it comes from.
PRESETS: dict[str, Reality] = {
    # today's behaviour: the execution world is the planner's own model
    "exact": Reality(),
    # a well-measured cell: friction and mass known to about 10% (a spring scale and a
    # tilt test), a millimetre of size error, motion capture of a good volume (OptiTrack
    # quotes sub-millimetre; 0.5 mm and 0.3 deg here), a frame of latency at 120 Hz, and
    # one controller cycle plus the network for commands (UR CB3: 8 ms at 125 Hz)
    "mild": Reality("mild", (0.9, 1.1), (0.9, 1.1), 0.001, 0.003, (0.9, 1.1), None,
                    0.0005, 0.005, 0.008, 0.016),
    # errors of the size a real cell shows: friction and mass off by about a third (Yu et
    # al. 2016 measure 10-30% variation of planar pushing friction across surfaces and
    # positions), 3 mm of size error, a centre of mass 1 cm off, a scatter larger than the
    # model's medium (b = 0.1, found again by `tamp calibrate`), 2 mm / 0.6 deg of
    # motion-capture noise (a cluttered, partly occluded volume), 20 ms of motion-capture
    # latency (Motive's pipeline plus NatNet) and 40 ms of command latency (ROS, ur_rtde,
    # the controller's speedL filter)
    "lab": Reality("lab", (0.67, 1.33), (0.67, 1.33), 0.003, 0.01, (0.67, 1.33), 0.1,
                   0.002, 0.01, 0.02, 0.04),
}

_RANGES = ("friction_scale", "mass_scale", "table_friction_scale")
_NONNEG = ("size_error_m", "com_offset_m", "mocap_noise_m", "mocap_noise_rad",
           "mocap_latency_s", "command_latency_s")


def _number(value: object, path: str, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RealityError(path, f"must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or v < 0 or (positive and v == 0):
        raise RealityError(path, f"must be a finite number {'> 0' if positive else '>= 0'}, "
                                 f"got {value!r}")
    return v


def _range(value: object, path: str) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise RealityError(path, f"must be [low, high], got {value!r}")
    low, high = (_number(v, f"{path}[{i}]", positive=True) for i, v in enumerate(value))
    if low > high:
        raise RealityError(path, f"low {low} is above high {high}")
    return low, high


def reality_from_dict(d: object, name: str = "custom") -> Reality:
    """Validate a plain dict (as loaded from YAML) into a Reality; RealityError names the
    bad field."""
    if not isinstance(d, Mapping):
        raise RealityError("reality", f"must be a mapping, got {type(d).__name__}")
    known = {f.name for f in dataclasses.fields(Reality)}
    unknown = sorted(str(k) for k in d if k not in known)
    if unknown:
        raise RealityError(unknown[0], f"unknown field (known: {', '.join(sorted(known))})")
    kw: dict[str, Any] = {"name": str(d.get("name", name))}
    for key in _RANGES:
        if key in d:
            kw[key] = _range(d[key], key)
    for key in _NONNEG:
        if key in d:
            kw[key] = _number(d[key], key)
    if d.get("b") is not None:
        kw["b"] = _number(d["b"], "b")
    return Reality(**kw)


def load_reality(spec: str | Path) -> Reality:
    """A preset by name (exact, mild, lab) or a YAML file. Raises RealityError with the
    field or the file's problem (unreadable, not UTF-8, not YAML, nested too deeply)."""
    if str(spec) in PRESETS:
        return PRESETS[str(spec)]
    path = Path(spec)
    if not path.suffix and not path.exists():
        raise RealityError("reality", f"unknown preset {str(spec)!r} "
                                      f"(presets: {', '.join(PRESETS)}; or a YAML file)")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise RealityError(str(path), f"cannot read: {exc.strerror or exc}") from None
    except UnicodeDecodeError:
        raise RealityError(str(path), "not UTF-8 text") from None
    except RecursionError:
        raise RealityError(str(path), "nested too deeply") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}: " if mark is not None else ""
        raise RealityError(str(path), f"not valid YAML: {where}"
                                      f"{getattr(exc, 'problem', None) or exc}") from None
    return reality_from_dict({} if data is None else data, path.stem)


@dataclass(frozen=True)
class Cell:
    """One episode's execution world, drawn from a Reality: the scene as it really is, its
    physics, the true b, centre-of-mass offsets (m, per object, planar) and the sensing and
    command errors."""

    scene: Scene
    physics: PhysicsConfig
    b: float
    com_offsets: tuple[tuple[float, float], ...] = ()
    mocap_noise_m: float = 0.0
    mocap_noise_rad: float = 0.0
    mocap_latency_s: float = 0.0
    command_latency_s: float = 0.0
    draws: dict = field(default_factory=dict)  #: what was drawn, for the record


def _object(obj: ObjectSpec, r: Reality, rng: np.random.Generator) -> ObjectSpec:
    size = tuple(max(1e-3, s + rng.uniform(-r.size_error_m, r.size_error_m))
                 for s in obj.size)
    return dataclasses.replace(obj, friction=obj.friction * rng.uniform(*r.friction_scale),
                               mass=obj.mass * rng.uniform(*r.mass_scale), size=size)


def draw(reality: Reality, scene: Scene, physics: PhysicsConfig, planner_b: float,
         rng: np.random.Generator) -> Cell:
    """The execution world of one episode: errors drawn from `reality` for `scene` (whose
    physics and b the planner assumes). The exact reality draws nothing."""
    if reality.exact:
        return Cell(scene, physics, planner_b)
    objects = tuple(_object(o, reality, rng) for o in scene.objects)
    radius = reality.com_offset_m * np.sqrt(rng.uniform(size=len(objects)))
    angle = rng.uniform(0.0, 2 * np.pi, size=len(objects))
    com = tuple((float(r * np.cos(a)), float(r * np.sin(a)))
                for r, a in zip(radius, angle, strict=True))
    table = physics.table_friction * rng.uniform(*reality.table_friction_scale)
    b = planner_b if reality.b is None else reality.b
    draws = {"friction": [o.friction for o in objects], "mass": [o.mass for o in objects],
             "com_offset_m": [list(c) for c in com], "table_friction": table, "b": b}
    return Cell(dataclasses.replace(scene, objects=objects),
                dataclasses.replace(physics, table_friction=table), b, com,
                reality.mocap_noise_m, reality.mocap_noise_rad, reality.mocap_latency_s,
                reality.command_latency_s, draws)
