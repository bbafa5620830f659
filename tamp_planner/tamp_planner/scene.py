"""Scenes as data: a table, objects, a goal and a gripper, loaded from YAML and validated.

Frame `table`: origin at the table's centre on its top surface, z up; metres, radians.
Sizes follow MuJoCo's convention: a box's `size` is its half-extents [x, y, z], a
cylinder's is [radius, half-height].

A scene file looks like::

    name: push-high-3
    task: push                  # push | clutter
    table:
      rects:                    # the table top as a union of rectangles (full sizes)
        - {center: [0.0, 0.0], size: [0.24, 0.6]}
    safe_margin: 0.05           # the safe zone is the table shrunk by this much
    goal: {center: [0.0, 0.15], radius: 0.04}   # push only; a clutter scene has none
    objects:
      - {name: box0, shape: box, size: [0.06, 0.06, 0.04], mass: 0.5, friction: 0.4,
         pose: [0.0, -0.2, 0.0], target: true}
    gripper: {pose: [0.0, -0.34, 0.0], opening: 0.05}

Every number is finite and at most MAX_MAGNITUDE (1000) in size: a tabletop scene has no
larger length, mass or friction, and a larger one would only overflow the physics. A bad
file or field is a SceneError with a one-line message that starts with the field
("objects[0].mass: must be > 0, got -1.0"), or, for the file as a whole, says what is wrong
with it ("not valid YAML: line 3 column 7: ...", "not UTF-8 text ...", "nested too deeply
...", "cannot read: No such file or directory", "is empty (no YAML document)").
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from .task import FAMILIES
from .yamlfile import YamlFileError, key_name, one_line, read_yaml, short_repr, type_name

SHAPES = ("box", "cylinder")
TASKS = tuple(FAMILIES)  #: the scene tasks: the families of `tamp_planner.task`
MAX_MAGNITUDE = 1e3  #: the largest number a scene may hold (m, kg, rad, friction)


class SceneError(ValueError):
    """A scene file or dict is malformed; the message (one line) starts with the offending
    field, or is the problem alone when it is the file's (`field` is then "")."""

    def __init__(self, field_path: str, problem: str) -> None:
        super().__init__(one_line(f"{field_path}: {problem}" if field_path else problem))
        self.field = field_path


@dataclass(frozen=True)
class Rect:
    """An axis-aligned rectangle of table top: centre (m) and full size (m)."""

    center: tuple[float, float]
    size: tuple[float, float]

    def distance_outside(self, xy: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Planar distance (m) from points xy (..., 2) to the rectangle shrunk by `margin`;
        0 inside. Returns (...,)."""
        half = np.array(self.size) / 2.0 - margin
        out = np.maximum(np.abs(np.asarray(xy, dtype=float) - np.array(self.center)) - half,
                         0.0)
        return np.hypot(out[..., 0], out[..., 1])

    def ray_span(self, xy: np.ndarray, direction: np.ndarray, margin: float = 0.0
                 ) -> tuple[float, float] | None:
        """The stretch (t0, t1) (m) of the ray xy + t * direction, t >= 0, that lies in the
        closed rectangle shrunk by `margin`; None where the ray misses it. xy, direction:
        (2,), direction a unit vector."""
        half = np.array(self.size) / 2.0 - margin
        t0, t1 = 0.0, math.inf
        for k in range(2):
            lo, hi = self.center[k] - half[k], self.center[k] + half[k]
            if abs(direction[k]) < 1e-12:  # parallel to this pair of sides
                if not lo <= xy[k] <= hi:
                    return None
                continue
            a, b = (lo - xy[k]) / direction[k], (hi - xy[k]) / direction[k]
            t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
        return (t0, t1) if t0 <= t1 else None


@dataclass(frozen=True)
class Table:
    """The table top, a union of rectangles, and its thickness (m)."""

    rects: tuple[Rect, ...]
    thickness: float = 0.04

    def distance_outside(self, xy: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Planar distance (m) from points to the table shrunk by `margin`; 0 inside.

        xy: (..., 2) points. Returns (...,). With margin = safe_margin this is d_P of Eq. 4.
        """
        xy = np.asarray(xy, dtype=float)
        best = np.full(xy.shape[:-1], np.inf)
        for r in self.rects:
            best = np.minimum(best, r.distance_outside(xy, margin))
        return best

    def exit_distance(self, xy: np.ndarray, direction: np.ndarray, margin: float = 0.0
                      ) -> float:
        """How far (m) a point xy (2,) can go along direction (2,) (any length > 0) before
        it leaves the table shrunk by `margin`: the first point of the ray outside every
        rectangle (the union's spans chained where they touch or overlap). 0 where xy is
        not on it."""
        xy = np.asarray(xy, dtype=float)
        d = np.asarray(direction, dtype=float)
        d = d / np.linalg.norm(d)
        spans = sorted(s for s in (r.ray_span(xy, d, margin) for r in self.rects) if s)
        reach = 0.0
        for t0, t1 in spans:
            if t0 > reach + 1e-9:  # a gap: the ray has left the table before this span
                break
            reach = max(reach, t1)
        return float(reach) if spans and spans[0][0] <= 1e-9 else 0.0

    def bounds(self) -> tuple[float, float, float, float]:
        """(xmin, xmax, ymin, ymax) of the table top (m)."""
        lo = np.min([np.array(r.center) - np.array(r.size) / 2 for r in self.rects], axis=0)
        hi = np.max([np.array(r.center) + np.array(r.size) / 2 for r in self.rects], axis=0)
        return float(lo[0]), float(hi[0]), float(lo[1]), float(hi[1])


@dataclass(frozen=True)
class ObjectSpec:
    """A free rigid object on the table. pose = [x, y, yaw] (m, m, rad)."""

    name: str
    shape: str
    size: tuple[float, ...]
    mass: float
    friction: float
    pose: tuple[float, float, float]
    target: bool = False
    rgba: tuple[float, float, float, float] | None = None

    @property
    def half_height(self) -> float:
        """Half of the object's height (m)."""
        return self.size[2] if self.shape == "box" else self.size[1]

    @property
    def footprint_radius(self) -> float:
        """Radius of the smallest circle around the footprint (m)."""
        return math.hypot(self.size[0], self.size[1]) if self.shape == "box" else self.size[0]


@dataclass(frozen=True)
class Goal:
    """A circular goal region: centre [x, y] (m) and radius R_g (m)."""

    center: tuple[float, float]
    radius: float


@dataclass(frozen=True)
class GripperSpec:
    """The planar gripper: start pose [x, y, yaw], finger opening and geometry (half sizes, m).

    The gripper faces its local +y; yaw 0 faces the table's +y. `opening` is the finger
    joint value: 0 = closed, `max_opening` = each finger max_opening from the centre.
    """

    pose: tuple[float, float, float]
    opening: float = 0.05
    max_opening: float = 0.05
    palm: tuple[float, float, float] = (0.07, 0.015, 0.02)
    finger: tuple[float, float, float] = (0.008, 0.03, 0.02)
    mass: float = 1.0

    @property
    def reach(self) -> float:
        """Distance (m) from the gripper origin to its fingertips along local +y."""
        return self.palm[1] + 2 * self.finger[1]


@dataclass(frozen=True)
class Scene:
    """A whole scene; see the module docstring for the YAML form. `goal` is None for the
    clutter task (its target is grasped, not pushed to a region)."""

    name: str
    task: str
    table: Table
    safe_margin: float
    goal: Goal | None
    objects: tuple[ObjectSpec, ...]
    gripper: GripperSpec
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def target(self) -> ObjectSpec:
        """The object the task is about (pushed into the goal, or grasped)."""
        return next(o for o in self.objects if o.target)

    @property
    def target_index(self) -> int:
        """Index of the target in `objects`."""
        return next(i for i, o in enumerate(self.objects) if o.target)

    def to_dict(self) -> dict[str, Any]:
        """Plain dict in the YAML form (lists, floats), loadable by `scene_from_dict`."""
        d = asdict(self)
        d["table"]["rects"] = [
            {"center": list(r["center"]), "size": list(r["size"])} for r in d["table"]["rects"]
        ]
        return _lists(d)

    def to_yaml(self) -> str:
        """The scene as YAML text."""
        return yaml.safe_dump(self.to_dict(), sort_keys=False, default_flow_style=None)


def _lists(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _lists(v) for k, v in x.items() if v is not None or k not in ("rgba", "goal")}
    if isinstance(x, (list, tuple)):
        return [_lists(v) for v in x]
    if isinstance(x, float):
        return round(x, 6)
    return x


# --- validation -------------------------------------------------------------------------


def _number(value: Any, path: str, *, positive: bool = False, nonneg: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise SceneError(path, f"must be a number, got {short_repr(value)}")
    try:
        v = float(value)
    except OverflowError:  # an integer beyond float
        v = math.inf
    if not math.isfinite(v):
        raise SceneError(path, f"must be finite, got {short_repr(value)}")
    if positive and v <= 0:
        raise SceneError(path, f"must be > 0, got {short_repr(value)}")
    if nonneg and v < 0:
        raise SceneError(path, f"must be >= 0, got {short_repr(value)}")
    if abs(v) > MAX_MAGNITUDE:
        raise SceneError(path, f"must be at most {MAX_MAGNITUDE:g} in size, got "
                         f"{short_repr(value)}")
    return v


def _vector(value: Any, path: str, n: int, **kw: bool) -> tuple[float, ...]:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise SceneError(path, f"must be a list of {n} numbers, got {short_repr(value)}")
    return tuple(_number(v, f"{path}[{i}]", **kw) for i, v in enumerate(value))


def _mapping(value: Any, path: str, required: Sequence[str],
             optional: Sequence[str] = ()) -> Mapping:
    if not isinstance(value, Mapping):
        if not path:
            raise SceneError("", "must be a mapping of scene fields (task, table, objects, "
                             f"gripper, ...), got {type_name(value)}")
        raise SceneError(path, f"must be a mapping, got {type_name(value)}")
    for key in required:
        if key not in value:
            raise SceneError(f"{path}.{key}" if path else key, "is missing")
    unknown = set(value) - set(required) - set(optional)
    if unknown:
        name = sorted(map(key_name, unknown))[0]
        raise SceneError(f"{path}.{name}" if path else name, "unknown field")
    return value


def _parse_object(d: Any, path: str) -> ObjectSpec:
    d = _mapping(d, path, ["name", "shape", "size", "mass", "friction", "pose"],
                 ["target", "rgba"])
    name = d["name"]
    if not isinstance(name, str) or not name.isidentifier():
        raise SceneError(f"{path}.name",
                         f"must be an identifier-like string, got {short_repr(name)}")
    shape = d["shape"]
    if not isinstance(shape, str) or shape not in SHAPES:
        raise SceneError(f"{path}.shape",
                         f"must be one of {', '.join(SHAPES)}, got {short_repr(shape)}")
    size = _vector(d["size"], f"{path}.size", 3 if shape == "box" else 2, positive=True)
    rgba = None
    if d.get("rgba") is not None:
        rgba = _vector(d["rgba"], f"{path}.rgba", 4, nonneg=True)
    target = d.get("target", False)
    if not isinstance(target, bool):
        raise SceneError(f"{path}.target", f"must be true or false, got {short_repr(target)}")
    return ObjectSpec(
        name=name, shape=shape, size=size,
        mass=_number(d["mass"], f"{path}.mass", positive=True),
        friction=_number(d["friction"], f"{path}.friction", positive=True),
        pose=_vector(d["pose"], f"{path}.pose", 3), target=target, rgba=rgba,
    )


def _parse_table(d: Any) -> Table:
    d = _mapping(d, "table", ["rects"], ["thickness"])
    rects = d["rects"]
    if not isinstance(rects, list) or not rects:
        raise SceneError("table.rects", "must be a non-empty list of {center, size}")
    parsed = []
    for i, r in enumerate(rects):
        r = _mapping(r, f"table.rects[{i}]", ["center", "size"])
        parsed.append(Rect(_vector(r["center"], f"table.rects[{i}].center", 2),
                           _vector(r["size"], f"table.rects[{i}].size", 2, positive=True)))
    thickness = _number(d.get("thickness", 0.04), "table.thickness", positive=True)
    return Table(tuple(parsed), thickness)


def _parse_gripper(d: Any) -> GripperSpec:
    d = _mapping(d, "gripper", ["pose"], ["opening", "max_opening", "palm", "finger", "mass"])
    g = GripperSpec(pose=_vector(d["pose"], "gripper.pose", 3))
    kw: dict[str, Any] = {"pose": g.pose}
    for key in ("opening", "max_opening", "mass"):
        if key in d:
            kw[key] = _number(d[key], f"gripper.{key}", nonneg=key == "opening",
                              positive=key != "opening")
    for key in ("palm", "finger"):
        if key in d:
            kw[key] = _vector(d[key], f"gripper.{key}", 3, positive=True)
    g = GripperSpec(**kw)
    if g.opening > g.max_opening:
        raise SceneError("gripper.opening", f"must be <= max_opening {g.max_opening}")
    return g


def _parse_goal(d: Any, task: str) -> Goal | None:
    if not FAMILIES[task].has_goal:
        if d is not None:
            raise SceneError("goal", f"a {task} scene has no goal region (the target is "
                             "grasped)")
        return None
    if d is None:
        raise SceneError("goal", "is missing")
    d = _mapping(d, "goal", ["center", "radius"])
    return Goal(_vector(d["center"], "goal.center", 2),
                _number(d["radius"], "goal.radius", positive=True))


def scene_from_dict(d: Any) -> Scene:
    """Validate a plain dict (as loaded from YAML) and build a Scene.

    Raises SceneError whose message begins with the bad field, e.g. `objects[0].mass`.
    """
    d = _mapping(d, "", ["task", "table", "objects", "gripper"],
                 ["name", "safe_margin", "meta", "goal"])
    task = d["task"]
    if not isinstance(task, str) or task not in TASKS:
        raise SceneError("task", f"must be one of {', '.join(TASKS)}, got {short_repr(task)}")
    table = _parse_table(d["table"])
    goal = _parse_goal(d.get("goal"), task)
    objs = d["objects"]
    if not isinstance(objs, list) or not objs:
        raise SceneError("objects", "must be a non-empty list")
    objects = tuple(_parse_object(o, f"objects[{i}]") for i, o in enumerate(objs))
    names = [o.name for o in objects]
    for i, n in enumerate(names):
        if n in names[:i]:
            raise SceneError(f"objects[{i}].name", f"duplicate name {n!r}")
    if sum(o.target for o in objects) != 1:
        raise SceneError("objects", "exactly one object must have target: true")
    for i, o in enumerate(objects):
        if table.distance_outside(np.array(o.pose[:2])) > 0:  # no overflow: |numbers| <= 1e3
            raise SceneError(f"objects[{i}].pose", f"{o.name} is not on the table")
    margin = _number(d.get("safe_margin", 0.05), "safe_margin", nonneg=True)
    meta = d.get("meta") or {}
    if not isinstance(meta, Mapping):
        raise SceneError("meta", "must be a mapping")
    name = d.get("name", "scene")
    if isinstance(name, (list, tuple, set, Mapping, bytes)):
        raise SceneError("name", f"must be a string, got {type_name(name)}")
    return Scene(name=str(name), task=task, table=table, safe_margin=margin, goal=goal,
                 objects=objects, gripper=_parse_gripper(d["gripper"]), meta=dict(meta))


def load_scene(path: str | Path) -> Scene:
    """Read and validate a YAML scene file. Every failure is a SceneError with a one-line
    message, an unreadable file (a directory, a missing file) and a file that is no YAML
    (random bytes, a syntax error, nesting too deep) included; see the module docstring."""
    try:
        data = read_yaml(path)
    except YamlFileError as exc:
        raise SceneError("", str(exc)) from None
    return scene_from_dict(data)
