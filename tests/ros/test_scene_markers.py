"""/tamp/scene markers: the table, safe zone, goal, every object and the gripper, in frame
table, where MuJoCo itself puts them."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from builtin_interfaces.msg import Time
from visualization_msgs.msg import Marker

from tamp_planner.ros.scene_markers import scene_markers
from tamp_planner.scenarios import make_scene
from tamp_planner.world import _TARGET_RGBA, World

SCENES = [("push-high", 0), ("push-L", 0), ("clutter", 1)]


def _yaw(m: Marker) -> float:
    q = m.pose.orientation
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


def _xyz(m: Marker) -> np.ndarray:
    return np.array([m.pose.position.x, m.pose.position.y, m.pose.position.z])


def _by_key(world: World, state: np.ndarray) -> dict[tuple[str, int], Marker]:
    markers = scene_markers(world, state, Time(sec=5)).markers
    keys = [(m.ns, m.id) for m in markers]
    assert len(keys) == len(set(keys))  # each (ns, id) once
    return dict(zip(keys, markers, strict=True))


def _moved(world: World) -> np.ndarray:
    """The start state with every object shifted and turned, the gripper moved and opened."""
    x0 = world.get_state()
    objects = world.object_poses(x0) + np.array([0.03, -0.02, 0.4])
    gripper = world.gripper_pose(x0) + np.array([0.05, 0.04, 0.3, -0.02])
    state = world.with_poses(x0, objects, gripper)
    right = world.model.joint("finger_right_joint").qposadr[0]
    state[world.index.qpos0 + right] = gripper[3]
    return state


@pytest.mark.parametrize(("task", "seed"), SCENES)
def test_every_object_once_with_its_type_size_and_pose(task: str, seed: int) -> None:
    world = World(make_scene(task, seed))
    state = _moved(world)
    markers = _by_key(world, state)
    assert {m.header.frame_id for m in markers.values()} == {"table"}
    objects = [m for m in markers.values() if m.ns == "objects"]
    assert sorted(m.text for m in objects) == sorted(world.object_names)
    poses, z = world.object_poses(state), world.object_positions(state)[:, 2]
    for i, obj in enumerate(world.scene.objects):
        m = markers["objects", i]
        assert m.text == obj.name
        assert m.type == (Marker.CUBE if obj.shape == "box" else Marker.CYLINDER)
        want = 2 * np.array(obj.size) if obj.shape == "box" else \
            2 * np.array([obj.size[0], obj.size[0], obj.size[1]])
        np.testing.assert_allclose([m.scale.x, m.scale.y, m.scale.z], want)
        np.testing.assert_allclose(_xyz(m), [*poses[i, :2], z[i]], atol=1e-9)
        assert math.remainder(_yaw(m) - poses[i, 2], 2 * math.pi) == pytest.approx(0, abs=1e-9)


@pytest.mark.parametrize(("task", "seed"), SCENES)
def test_markers_sit_where_mujoco_puts_the_geoms(task: str, seed: int) -> None:
    world = World(make_scene(task, seed))
    state = _moved(world)
    markers = _by_key(world, state)
    data = mujoco.MjData(world.model)
    mujoco.mj_setState(world.model, data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    mujoco.mj_forward(world.model, data)
    geoms = {("gripper", 0): "palm", ("gripper", 1): "finger_left_geom",
             ("gripper", 2): "finger_right_geom"}
    geoms.update({("objects", i): f"{n}_geom" for i, n in enumerate(world.object_names)})
    geoms.update({("table", i): f"table_{i}" for i in range(len(world.scene.table.rects))})
    for key, geom in geoms.items():
        g = world.model.geom(geom).id
        np.testing.assert_allclose(_xyz(markers[key]), data.geom_xpos[g], atol=1e-9,
                                   err_msg=str(key))
        xmat = data.geom_xmat[g].reshape(3, 3)
        assert _yaw(markers[key]) == pytest.approx(math.atan2(xmat[1, 0], xmat[0, 0]), abs=1e-9)
        size = world.model.geom_size[g]
        if markers[key].type == Marker.CUBE:
            np.testing.assert_allclose([markers[key].scale.x, markers[key].scale.y,
                                        markers[key].scale.z], 2 * size, err_msg=str(key))


@pytest.mark.parametrize(("task", "seed"), SCENES)
def test_table_safe_zone_and_goal(task: str, seed: int) -> None:
    world = World(make_scene(task, seed))
    scene = world.scene
    markers = _by_key(world, world.get_state())
    rects = scene.table.rects
    assert {k for k in markers if k[0] == "table"} == {("table", i) for i in range(len(rects))}
    for i, r in enumerate(rects):
        zone = markers["safe_zone", i]
        assert zone.type == Marker.LINE_STRIP and zone.points[0] == zone.points[-1]
        xy = np.array([[p.x, p.y] for p in zone.points])
        half = np.array(r.size) / 2 - scene.safe_margin
        np.testing.assert_allclose(np.abs(xy - r.center).max(axis=0), half)
        assert markers["table", i].pose.position.z == pytest.approx(-scene.table.thickness / 2)
    if scene.goal is None:
        assert not any(k[0] == "goal" for k in markers)
    else:
        goal = markers["goal", 0]
        assert goal.type == Marker.CYLINDER
        assert goal.scale.x == pytest.approx(2 * scene.goal.radius)
        np.testing.assert_allclose(_xyz(goal)[:2], scene.goal.center)


def test_the_target_has_its_own_colour() -> None:
    world = World(make_scene("clutter", 1))
    markers = _by_key(world, world.get_state())
    colours = {i: (m.color.r, m.color.g, m.color.b, m.color.a)
               for (ns, i), m in markers.items() if ns == "objects"}
    target = colours.pop(world.target_index)
    np.testing.assert_allclose(target, _TARGET_RGBA, atol=1e-6)
    assert colours and all(not np.allclose(c, target) for c in colours.values())


@pytest.mark.parametrize(("task", "seed"), SCENES)
def test_ids_are_stable_and_poses_follow_the_state(task: str, seed: int) -> None:
    world = World(make_scene(task, seed))
    before, after = _by_key(world, world.get_state()), _by_key(world, _moved(world))
    assert set(before) == set(after)
    for key in before:
        moves = not np.allclose(_xyz(before[key]), _xyz(after[key]))
        assert moves == (key[0] in ("objects", "gripper")), key
    finger_gap = [np.linalg.norm(_xyz(m[("gripper", 1)]) - _xyz(m[("gripper", 2)]))
                  for m in (before, after)]
    assert finger_gap[1] == pytest.approx(finger_gap[0] - 2 * 0.02)  # each finger 2 cm further in
