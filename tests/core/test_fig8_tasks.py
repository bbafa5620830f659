"""Fig. 8's tasks: push-changing (a wide part narrowing into a strip) and push-L (an L whose
corner the push must turn), and the corner routing of the push path they need."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tamp_planner import scenarios
from tamp_planner.actions import (
    CLEARANCE,
    _rotate,
    get_action_sequences,
    object_extent,
    push_path,
    push_route,
    straight_line,
)
from tamp_planner.episode import run_episode
from tamp_planner.scenarios import make_scene
from tamp_planner.scene import scene_from_dict
from tamp_planner.world import World

NEW_TASKS = ("push-changing", "push-L")


# --- the single-rectangle push path as it was before corner routing (a frozen copy, with
# the later fix for a gripper behind the contact line but off to one side) ---------------


def _old_push_direction(world: World, state: np.ndarray) -> np.ndarray:
    obj = world.object_poses(state)[world.target_index]
    to_goal = np.array(world.scene.goal.center) - obj[:2]
    dist = float(np.linalg.norm(to_goal))
    return to_goal / dist if dist > 1e-9 else np.array([0.0, 1.0])


def _old_push_path(world: World, state: np.ndarray) -> np.ndarray:
    grip = world.gripper_pose(state)[:2]
    obj = world.object_poses(state)[world.target_index]
    d = _old_push_direction(world, state)
    side_dir = np.array([-d[1], d[0]])
    along_ext = object_extent(world, world.target_index, _rotate(d, -obj[2]))
    side_ext = object_extent(world, world.target_index, _rotate(side_dir, -obj[2]))
    standoff = along_ext + world.scene.gripper.reach
    goal = np.array(world.scene.goal.center)
    rel = grip - obj[:2]
    along, lateral = float(rel @ d), float(rel @ side_dir)
    if along <= -0.5 * standoff and abs(lateral) <= side_ext:
        return np.stack([grip, goal - d * min(standoff, -along)])
    end = goal - d * standoff
    if along <= -standoff:
        return np.stack([grip, obj[:2] - d * standoff, end])
    clear = side_ext + world.scene.gripper.palm[0] + CLEARANCE
    side = 1.0 if lateral >= 0 else -1.0
    waypoints = [grip]
    if abs(lateral) < clear:
        waypoints.append(obj[:2] + side_dir * side * clear + d * max(along, -standoff))
    waypoints += [obj[:2] + side_dir * side * clear - d * standoff, obj[:2] - d * standoff, end]
    return np.stack(waypoints)


def _states(world: World) -> list[np.ndarray]:
    """The start, and the gripper all round the object (behind, beside, ahead), and the
    object displaced towards an edge."""
    x0 = world.get_state()
    obj = world.object_poses(x0)[world.target_index]
    states = [x0]
    for angle in np.linspace(0.0, 2 * np.pi, 9)[:-1]:
        grip = obj[:2] + 0.18 * np.array([math.cos(angle), math.sin(angle)])
        states.append(world.with_poses(x0, gripper=[grip[0], grip[1], angle]))
    # behind the contact line but off to one side (the state that froze TAMPC)
    d = _old_push_direction(world, x0)
    grip = obj[:2] - 0.25 * d + 0.12 * np.array([-d[1], d[0]])
    states.append(world.with_poses(x0, gripper=[grip[0], grip[1], 0.0]))
    return states


def test_from_behind_and_aside_the_push_goes_straight_in() -> None:
    """The first of four actions makes real progress (it used to come out near zero)."""
    world = World(make_scene("push-high", 1))
    state = _states(world)[-1]
    path = push_path(world, state)
    assert len(path) == 3
    u = straight_line(world, state, 4, 0.5, world.task.path(world, state))
    speeds = np.linalg.norm(u[:, :2], axis=1)
    assert speeds[0] == pytest.approx(speeds.mean(), rel=0.1) and speeds[0] > 0.05


@pytest.mark.parametrize("task", ["push-low", "push-high"])
@pytest.mark.parametrize("seed", range(5))
def test_single_rect_paths_and_candidates_are_unchanged(task: str, seed: int) -> None:
    world = World(make_scene(task, seed))
    for state in _states(world):
        new_path = push_path(world, state)
        np.testing.assert_array_equal(new_path, _old_push_path(world, state))
        np.testing.assert_array_equal(world.task.path(world, state)[1],
                                      _old_push_direction(world, state))
        new = get_action_sequences(world, state, 1, 10, 5, 0.5, world.task.path(world, state))
        old_path = (_old_push_path(world, state), _old_push_direction(world, state))
        old = get_action_sequences(world, state, 1, 10, 5, 0.5, old_path)
        assert len(new) == len(old)
        for a, b in zip(new, old, strict=True):
            np.testing.assert_array_equal(a, b)


# --- the generators ------------------------------------------------------------------------


@pytest.mark.parametrize("task", NEW_TASKS)
def test_same_seed_same_scene(task: str) -> None:
    assert make_scene(task, 3) == make_scene(task, 3)
    assert make_scene(task, 4) != make_scene(task, 3)
    # the same object and start as push-low and push-high of that seed
    assert make_scene(task, 3).objects == make_scene("push-high", 3).objects


@pytest.mark.parametrize("task", NEW_TASKS)
def test_object_starts_in_the_first_part_and_the_goal_lies_in_the_second(task: str) -> None:
    for seed in range(30):
        scene = make_scene(task, seed)
        first, second = scene.table.rects
        (obj,) = scene.objects
        xy = np.array(obj.pose[:2])
        assert obj.target and scene.task == "push"
        assert scene.table.distance_outside(xy, scene.safe_margin) == 0.0  # on, and safe
        assert np.all(np.abs(xy - first.center) <= np.array(first.size) / 2 - scene.safe_margin)
        assert scene.gripper.pose[1] < obj.pose[1] - scene.gripper.reach  # behind it
        goal = np.array(scene.goal.center)
        assert scene.table.distance_outside(goal, scene.safe_margin + scene.goal.radius) == 0.0
        # the goal is off the first part: in the strip beyond the wide part, or the L's
        # second arm beyond the first
        assert np.any(np.abs(goal - first.center) > np.array(first.size) / 2)
        assert np.all(np.abs(goal - second.center) <= np.array(second.size) / 2)


def test_the_strip_is_narrow_and_the_goal_small() -> None:
    scene = make_scene("push-changing", 0)
    wide, strip = scene.table.rects
    high = make_scene("push-high", 0)
    assert strip.size[0] == high.table.rects[0].size[0] < wide.size[0]
    assert scene.goal.radius <= high.goal.radius
    # the safe zone has no gap where the strip leaves the wide part
    axis = np.stack([np.zeros(50), np.linspace(-0.2, scene.goal.center[1], 50)], axis=1)
    assert np.all(scene.table.distance_outside(axis, scene.safe_margin) == 0.0)


@pytest.mark.parametrize("task", NEW_TASKS)
def test_yaml_round_trip(task: str) -> None:
    import yaml

    scene = make_scene(task, 5)
    back = scene_from_dict(yaml.safe_load(scene.to_yaml()))
    assert back.to_dict() == scene.to_dict()
    for a, b in zip(back.table.rects, scene.table.rects, strict=True):
        np.testing.assert_allclose(a.center + a.size, b.center + b.size, atol=1e-6)
    np.testing.assert_allclose(back.goal.center, scene.goal.center, atol=1e-6)
    np.testing.assert_allclose(back.objects[0].pose, scene.objects[0].pose, atol=1e-6)


# --- corner routing ----------------------------------------------------------------------


def _inside(world: World, points: np.ndarray) -> bool:
    scene = world.scene
    return bool(np.all(scene.table.distance_outside(points, scene.safe_margin) == 0.0))


def _segments(route: np.ndarray, step: float = 0.005) -> np.ndarray:
    parts = [a + np.linspace(0, 1, max(2, int(np.linalg.norm(b - a) / step)))[:, None] * (b - a)
             for a, b in zip(route[:-1], route[1:], strict=True)]
    return np.concatenate(parts)


@pytest.mark.parametrize("seed", range(10))
def test_the_L_route_turns_the_corner_inside_the_safe_zone(seed: int) -> None:
    world = World(make_scene("push-L", seed))
    x0 = world.get_state()
    route = push_route(world, x0)
    # the arms' overlap
    corner = np.array([0.0, scenarios.TABLE_LENGTH / 2 - scenarios.HIGH_WIDTH / 2])
    assert len(route) == 3
    np.testing.assert_allclose(route[1], corner)
    np.testing.assert_allclose(route[-1], world.scene.goal.center)
    assert _inside(world, route) and _inside(world, _segments(route))
    # the push heads for the corner (up the first arm), not straight at the goal
    assert world.task.path(world, x0)[1][1] > 0.99
    # the gripper pushes up to the corner, goes round the target there and pushes it along
    # the second arm: both push legs end one contact standoff behind their waypoint
    path = push_path(world, x0)
    assert abs(path[1][0] - corner[0]) < 0.01 and path[1][1] < corner[1]
    behind = path[-1] - world.scene.goal.center
    np.testing.assert_allclose(path[-2] - corner, behind, atol=1e-12)
    assert behind[0] < -0.1 and abs(behind[1]) < 1e-9
    assert len(path) > 3 and np.all(path[2:-1, 0] < corner[0] + 0.01)


def test_a_target_in_sight_of_the_goal_is_pushed_straight() -> None:
    world = World(make_scene("push-L", 0))
    x0 = world.get_state()
    corner = np.array([0.0, scenarios.TABLE_LENGTH / 2 - scenarios.HIGH_WIDTH / 2])
    at_corner = world.with_poses(x0, objects=[[corner[0], corner[1], 0.0]],
                                 gripper=[-0.2, corner[1], -math.pi / 2])
    route = push_route(world, at_corner)
    assert len(route) == 2 and np.allclose(world.task.path(world, at_corner)[1], [1.0, 0.0])
    assert len(push_path(world, at_corner)) == 2  # already behind it: the paper's line


# --- short episodes ------------------------------------------------------------------------


def test_tampc_pushes_fast_in_the_wide_part_then_slower_on_the_strip() -> None:
    r = run_episode(make_scene("push-changing", 3), "tampc", 0.05, 3)  # low uncertainty
    assert r.success, r
    first, strip = np.mean(r.action_speeds[:2]), np.mean(r.action_speeds[-3:])
    assert first > 0.3  # fast while the wide part is ahead ...
    assert strip < 0.67 * first  # ... slower on the strip


def test_tampc_turns_the_corner_of_the_L() -> None:
    scene = make_scene("push-L", 1)
    world = World(scene)
    assert len(push_route(world, world.get_state())) == 3  # the goal is round the corner
    r = run_episode(scene, "tampc", 0.0, 1)
    assert r.success and r.final_goal_distance_m == 0.0, r
