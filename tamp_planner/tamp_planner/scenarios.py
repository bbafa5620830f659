"""The scenarios: scene generators by name (push-low, push-high, push-changing, push-L,
clutter), following Sec. 8.1 and its footnotes.

A scenario is a generator; the scenes it makes belong to a task family (`tamp_planner.task`:
push or clutter), named in each scene's `task`. Every generator takes a seed and returns
the same Scene for the same seed.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .scene import Goal, GripperSpec, ObjectSpec, Rect, Scene, Table

#: Footnote ranges (uniform), MuJoCo half sizes: box x-y half-extents, box half-height,
#: cylinder radius, cylinder half-height (m), mass (kg), friction. (paper)
BOX_XY = (0.05, 0.075)
BOX_Z = (0.036, 0.05)
CYL_R = (0.04, 0.07)
CYL_Z = (0.04, 0.05)
MASS = (0.2, 0.8)
FRICTION = (0.2, 0.6)

#: Table length along y (m) and the start 0.1 m from its lower edge on the centre axis. (paper)
TABLE_LENGTH = 0.6
START_FROM_EDGE = 0.1
#: Std of the start position (m). The footnote says "variance of 0.01 m"; read as a std,
#: since a 0.1 m std would put starts off a 0.6 m table. chosen.
START_STD = 0.01
#: Start yaw of a box, uniform in +-this (rad). chosen: the paper does not say.
START_YAW = 0.2

#: High accuracy: a narrow strip and a small goal; low accuracy: a wide table, a large goal.
#: Widths, goal centres and radii (m) are chosen (the paper shows them only in Fig. 1):
#: the strip leaves the largest box 5 cm either side; the low goal is reached in one push.
HIGH_WIDTH, HIGH_GOAL, HIGH_RADIUS = 0.25, (0.0, 0.15), 0.04
LOW_WIDTH, LOW_GOAL, LOW_RADIUS = 1.0, (0.0, 0.1), 0.15
SAFE_MARGIN = 0.05
#: Gap (m) between the fingertips and the object at the start. chosen.
START_GAP = 0.01


def random_object(rng: np.random.Generator, name: str, xy: tuple[float, float],
                  target: bool) -> ObjectSpec:
    """A box or a cylinder with the footnote's random size, mass and friction."""
    shape = "box" if rng.random() < 0.5 else "cylinder"
    if shape == "box":
        size = (rng.uniform(*BOX_XY), rng.uniform(*BOX_XY), rng.uniform(*BOX_Z))
        yaw = rng.uniform(-START_YAW, START_YAW)
    else:
        size = (rng.uniform(*CYL_R), rng.uniform(*CYL_Z))
        yaw = 0.0
    return ObjectSpec(name=name, shape=shape, size=tuple(float(s) for s in size),
                      mass=float(rng.uniform(*MASS)), friction=float(rng.uniform(*FRICTION)),
                      pose=(float(xy[0]), float(xy[1]), float(yaw)), target=target)


def extent_along_y(obj: ObjectSpec) -> float:
    """Half-extent (m) of an object's footprint along the table's y axis."""
    if obj.shape == "cylinder":
        return obj.size[0]
    yaw = obj.pose[2]
    return abs(obj.size[0] * math.sin(yaw)) + abs(obj.size[1] * math.cos(yaw))


def _push_scene(seed: int, name: str, width: float, goal: tuple[float, float],
                radius: float) -> Scene:
    rng = np.random.default_rng(seed)
    start = rng.normal((0.0, -TABLE_LENGTH / 2 + START_FROM_EDGE), START_STD)
    obj = random_object(rng, "object", (float(start[0]), float(start[1])), target=True)
    gripper = GripperSpec(pose=(obj.pose[0], 0.0, 0.0))
    gy = obj.pose[1] - extent_along_y(obj) - gripper.reach - START_GAP
    gripper = GripperSpec(pose=(obj.pose[0], float(gy), 0.0))
    return Scene(
        name=f"{name}-{seed}", task="push",
        table=Table((Rect((0.0, 0.0), (width, TABLE_LENGTH)),)),
        safe_margin=SAFE_MARGIN, goal=Goal(goal, radius), objects=(obj,), gripper=gripper,
        meta={"generator": name, "seed": seed},
    )


def push_high(seed: int) -> Scene:
    """High-accuracy push: a 0.25 m wide strip and a 4 cm goal (Fig. 1, top)."""
    return _push_scene(seed, "push-high", HIGH_WIDTH, HIGH_GOAL, HIGH_RADIUS)


def push_low(seed: int) -> Scene:
    """Low-accuracy push: a 1 m wide table and a 15 cm goal (Fig. 1, bottom)."""
    return _push_scene(seed, "push-low", LOW_WIDTH, LOW_GOAL, LOW_RADIUS)


#: Fig. 8 (top), the changing environment: push-low's wide table with push-high's 0.25 m
#: strip leaving its far edge, push-high's 4 cm goal in it. The strip's length beyond the
#: edge and the goal's depth into it (m). chosen: docs/results.md ("Why the Fig. 8 tables")
CHANGING_STRIP_LENGTH, CHANGING_GOAL_DEPTH = 0.5, 0.35
#: How far (m) the strip reaches into the wide part. chosen: more than twice the safe margin,
#: so that the two rectangles' safe zones overlap and the safe zone has no gap there.
CHANGING_OVERLAP = 0.2
#: Fig. 8 (bottom), the L: a first arm along +y and a second leaving its far end to the
#: right, both push-high's strip, its goal 0.15 m before the second arm's end. The second
#: arm's length beyond the first (m). chosen: docs/results.md ("Why the Fig. 8 tables")
L_ARM, L_GOAL_FROM_END = 0.45, 0.15


def _pushed_object(rng: np.random.Generator) -> tuple[ObjectSpec, GripperSpec]:
    """The footnote's object near the lower end (as in `_push_scene`, the same draws), and
    the gripper behind it, facing +y."""
    start = rng.normal((0.0, -TABLE_LENGTH / 2 + START_FROM_EDGE), START_STD)
    obj = random_object(rng, "object", (float(start[0]), float(start[1])), target=True)
    gy = obj.pose[1] - extent_along_y(obj) - GripperSpec(pose=(0.0, 0.0, 0.0)).reach - START_GAP
    return obj, GripperSpec(pose=(obj.pose[0], float(gy), 0.0))


def _union_scene(seed: int, name: str, rects: tuple[Rect, ...], goal: tuple[float, float],
                 radius: float) -> Scene:
    obj, gripper = _pushed_object(np.random.default_rng(seed))
    return Scene(
        name=f"{name}-{seed}", task="push", table=Table(rects), safe_margin=SAFE_MARGIN,
        goal=Goal(goal, radius), objects=(obj,), gripper=gripper,
        meta={"generator": name, "seed": seed},
    )


def push_changing(seed: int) -> Scene:
    """Changing environment (Fig. 8, top): a 1.0 x 0.6 m wide part narrowing into a 0.25 m
    strip with a 4 cm goal in it; the object starts in the wide part."""
    top = TABLE_LENGTH / 2
    strip_y = (top - CHANGING_OVERLAP, top + CHANGING_STRIP_LENGTH)
    rects = (Rect((0.0, 0.0), (LOW_WIDTH, TABLE_LENGTH)),
             Rect((0.0, sum(strip_y) / 2), (HIGH_WIDTH, strip_y[1] - strip_y[0])))
    return _union_scene(seed, "push-changing", rects, (0.0, top + CHANGING_GOAL_DEPTH),
                        HIGH_RADIUS)


def push_L(seed: int) -> Scene:
    """L-shaped table (Fig. 8, bottom): up a 0.25 m wide arm, round the corner, along a second
    arm to the right to a 4 cm goal; the object starts at the lower end of the first arm."""
    top, half = TABLE_LENGTH / 2, HIGH_WIDTH / 2
    right = half + L_ARM
    rects = (Rect((0.0, 0.0), (HIGH_WIDTH, TABLE_LENGTH)),
             Rect(((right - half) / 2, top - half), (right + half, HIGH_WIDTH)))
    return _union_scene(seed, "push-L", rects, (right - L_GOAL_FROM_END, top - half), HIGH_RADIUS)


#: Clutter (Sec. 8.2): table (full x, y size, m), objects per scene (D, inclusive), the
#: gripper's start. chosen: room for 8 objects with the gripper starting clear of them.
CLUTTER_TABLE = (0.8, 0.8)
CLUTTER_OBJECTS = (3, 8)
CLUTTER_START = (0.0, -0.33, 0.0)
#: The clutter gripper opens 0.15 m (2 x 0.075), a little more than a Robotiq 2F-140, with
#: 8 cm fingers, so that every target fits. chosen.
CLUTTER_GRIPPER = GripperSpec(pose=CLUTTER_START, opening=0.075, max_opening=0.075,
                              palm=(0.095, 0.015, 0.02), finger=(0.008, 0.04, 0.02))
#: The target's half-width across the hand is capped so that it fits the open hand with
#: 1.5 cm either side (footnote ranges otherwise). chosen.
TARGET_MAX_HALF_WIDTH = 0.06
#: Where the target goes (m): centre region, or within EDGE_BAND of the safe zone's side or
#: far boundary with probability NEAR_EDGE ("near an edge in some scenes"). chosen.
TARGET_X, TARGET_Y = (-0.2, 0.2), (0.0, 0.22)
NEAR_EDGE, EDGE_BAND = 0.5, 0.03
#: 1-2 obstacles go between the gripper and the target, at this fraction of the way, off
#: the straight line by this much (m) either side, so that a finger or the palm's corner
#: meets them; the rest anywhere. chosen.
IN_WAY_FRACTION, IN_WAY_OFFSET = (0.35, 0.75), (0.06, 0.12)
#: Obstacles' centres keep this much (m) more than the safe margin from the edges. chosen:
#: the noise of Eq. 11 moves every object while the gripper moves, touched or not (10
#: actions at 0.1 m/s drift an untouched object 1.6 cm median, 4.6 cm at the 95th
#: percentile), so obstacles on the safe zone's border drifted off the table.
OBSTACLE_INSET = 0.05
#: Clearance (m) between footprints, and around the gripper's start. chosen.
CLEARANCE, GRIPPER_CLEARANCE = 0.01, 0.13
PLACEMENT_TRIES = 200


def _graspable_object(rng: np.random.Generator, name: str, xy: tuple[float, float]) -> ObjectSpec:
    """A target from the footnote ranges that fits the hand (redrawn until it does)."""
    while True:
        obj = random_object(rng, name, xy, target=True)
        half_width = obj.size[0] if obj.shape == "cylinder" else max(obj.size[:2])
        if half_width <= TARGET_MAX_HALF_WIDTH:
            return obj


def _target_xy(rng: np.random.Generator, half: tuple[float, float]) -> tuple[float, float]:
    """The target's centre: centre region, or near a side or the far safe-zone boundary."""
    x, y = rng.uniform(*TARGET_X), rng.uniform(*TARGET_Y)
    if rng.random() < NEAR_EDGE:
        inset = rng.uniform(0.0, EDGE_BAND)
        side = rng.integers(3)  # left, right, far
        if side < 2:
            x = (1.0 if side else -1.0) * (half[0] - SAFE_MARGIN - inset)
        else:
            y = half[1] - SAFE_MARGIN - inset
    return float(x), float(y)


def _free(obj: ObjectSpec, placed: list[ObjectSpec], half: tuple[float, float]) -> bool:
    """Inside the safe zone (obstacles: OBSTACLE_INSET further in), clear of the other
    footprints and of the gripper's start."""
    x, y, _ = obj.pose
    inset = SAFE_MARGIN + (0.0 if obj.target else OBSTACLE_INSET)
    if abs(x) > half[0] - inset or abs(y) > half[1] - inset:
        return False
    if math.hypot(x - CLUTTER_START[0], y - CLUTTER_START[1]) < obj.footprint_radius + \
            GRIPPER_CLEARANCE:
        return False
    return all(math.hypot(x - o.pose[0], y - o.pose[1])
               >= obj.footprint_radius + o.footprint_radius + CLEARANCE for o in placed)


def _obstacle_xy(rng: np.random.Generator, index: int, in_way: int,
                 target: ObjectSpec, half: tuple[float, float]) -> tuple[float, float]:
    """A candidate obstacle centre: on the way to the target for the first `in_way`."""
    if index < in_way:
        start = np.array(CLUTTER_START[:2]) + np.array([0.0, CLUTTER_GRIPPER.reach])
        to = np.array(target.pose[:2]) - start
        side = np.array([-to[1], to[0]]) / max(float(np.linalg.norm(to)), 1e-9)
        offset = rng.uniform(*IN_WAY_OFFSET) * rng.choice((-1.0, 1.0))
        p = start + rng.uniform(*IN_WAY_FRACTION) * to + offset * side
        return float(p[0]), float(p[1])
    lim = np.array(half) - SAFE_MARGIN - OBSTACLE_INSET
    return float(rng.uniform(-lim[0], lim[0])), float(rng.uniform(-lim[1], lim[1]))


def clutter(seed: int) -> Scene:
    """Grasping in clutter (Fig. 6): D = 3-8 boxes and cylinders without overlap on a
    0.8 x 0.8 m table, one of them the target (green), 1-2 of the others in its way; in
    about half the scenes the target sits near an edge."""
    rng = np.random.default_rng(seed)
    half = (CLUTTER_TABLE[0] / 2, CLUTTER_TABLE[1] / 2)
    n_objects = int(rng.integers(CLUTTER_OBJECTS[0], CLUTTER_OBJECTS[1] + 1))
    while True:
        target = _graspable_object(rng, "target", _target_xy(rng, half))
        if _free(target, [], half):
            break
    placed = [target]
    in_way = int(rng.integers(1, 3))
    for i in range(n_objects - 1):
        for _ in range(PLACEMENT_TRIES):
            obj = random_object(rng, f"obstacle{i}", _obstacle_xy(rng, i, in_way, target, half),
                                target=False)
            if _free(obj, placed, half):
                placed.append(obj)
                break
    return Scene(
        name=f"clutter-{seed}", task="clutter",
        table=Table((Rect((0.0, 0.0), CLUTTER_TABLE),)), safe_margin=SAFE_MARGIN, goal=None,
        objects=tuple(placed), gripper=CLUTTER_GRIPPER,
        meta={"generator": "clutter", "seed": seed, "objects_drawn": n_objects},
    )


#: The scenarios by name.
SCENARIOS: dict[str, Callable[[int], Scene]] = {
    "push-low": push_low,
    "push-high": push_high,
    "push-changing": push_changing,
    "push-L": push_L,
    "clutter": clutter,
}


def family(scenario: str) -> str:
    """The task family (`tamp_planner.task`) of a scenario's scenes."""
    return make_scene(scenario, 0).task


def make_scene(scenario: str, seed: int) -> Scene:
    """The seeded scene of a scenario. Raises ValueError for an unknown scenario."""
    try:
        gen = SCENARIOS[scenario]
    except KeyError:
        raise ValueError(f"unknown scenario {scenario!r}; known: {', '.join(SCENARIOS)}"
                         ) from None
    return gen(seed)
