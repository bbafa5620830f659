"""Grasping in clutter: scenes, the grasp cost and checks, the grasp, whole episodes."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from tamp_planner import grasp
from tamp_planner.actions import get_action_sequences
from tamp_planner.config import CostWeights, PlannerConfig
from tamp_planner.episode import Executor, Observation, final_verdict, ready, run_episode
from tamp_planner.scenarios import CLUTTER_OBJECTS, TARGET_MAX_HALF_WIDTH, make_scene
from tamp_planner.scene import SceneError, scene_from_dict
from tamp_planner.world import World


def _hand_pose(world: World, yaw: float = 0.0, extra: float = 0.0) -> np.ndarray:
    """Gripper [x, y, yaw] that puts the hand point `extra` m short of the target."""
    tx, ty, _ = world.scene.target.pose
    fwd = np.array([-math.sin(yaw), math.cos(yaw)])
    g = np.array([tx, ty]) - fwd * (grasp.hand_offset(world) + extra)
    return np.array([g[0], g[1], yaw])


def _lone_target_scene(seed: int = 0):
    """clutter-`seed` with its obstacles removed: the target alone ahead of the gripper."""
    scene = make_scene("clutter", seed)
    target = dataclasses.replace(scene.target, pose=(0.0, 0.0, 0.0))
    return dataclasses.replace(scene, objects=(target,))


@pytest.mark.parametrize("seed", range(12))
def test_clutter_scenes_are_seeded_valid_and_graspable(seed: int) -> None:
    scene = make_scene("clutter", seed)
    assert scene == make_scene("clutter", seed)
    assert scene.task == "clutter" and scene.goal is None
    assert CLUTTER_OBJECTS[0] <= len(scene.objects) <= CLUTTER_OBJECTS[1]
    assert sum(o.target for o in scene.objects) == 1
    objs = scene.objects
    for i, a in enumerate(objs):
        assert scene.table.distance_outside(np.array(a.pose[:2]), scene.safe_margin) == 0.0
        for b in objs[i + 1:]:
            gap = math.dist(a.pose[:2], b.pose[:2]) - a.footprint_radius - b.footprint_radius
            assert gap > 0, (a.name, b.name)
    t = scene.target
    assert (t.size[0] if t.shape == "cylinder" else max(t.size[:2])) <= TARGET_MAX_HALF_WIDTH
    assert TARGET_MAX_HALF_WIDTH < scene.gripper.max_opening
    back = scene_from_dict(scene.to_dict())  # the YAML form round-trips, without a goal
    assert back.to_dict() == scene.to_dict() and back.goal is None


def test_some_clutter_targets_sit_near_an_edge() -> None:
    near = [make_scene("clutter", s).target.pose for s in range(20)]
    near = [p for p in near if max(abs(p[0]), abs(p[1])) > 0.3]
    assert 3 <= len(near) <= 17


def test_goal_rules_per_task() -> None:
    scene = make_scene("clutter", 0).to_dict()
    scene["goal"] = {"center": [0.0, 0.0], "radius": 0.1}
    with pytest.raises(SceneError, match="^goal: a clutter scene has no goal"):
        scene_from_dict(scene)
    push = make_scene("push-low", 0).to_dict()
    del push["goal"]
    with pytest.raises(SceneError, match="^goal: is missing"):
        scene_from_dict(push)


def test_grasp_terminal_cost_is_distance_and_angle_beyond_tolerance() -> None:
    world = World(_lone_target_scene(1))
    x0 = world.get_state()
    w = CostWeights()
    at = world.with_poses(x0, gripper=_hand_pose(world))
    assert world.task.terminal(world, at, w) == pytest.approx(0.0)
    assert grasp.grasp_errors(world, at)[0] == pytest.approx(0.0, abs=1e-9)
    short = world.with_poses(x0, gripper=_hand_pose(world, extra=0.1))
    expected = (0.1 - grasp.HAND_TOLERANCE) ** 2
    assert world.task.terminal(world, short, w) == pytest.approx(expected)
    # turned 0.5 rad away about the palm's centre: the angle term counts, beyond 0.15 rad
    g = world.gripper_pose(short)[:3].copy()
    g[2] = 0.5
    turned = world.with_poses(x0, gripper=g)
    d_t, phi = grasp.grasp_errors(world, turned)
    assert phi == pytest.approx(0.5, abs=1e-6)
    assert world.task.terminal(world, turned, w) == pytest.approx(
        max(d_t - grasp.HAND_TOLERANCE, 0) ** 2 + w.w_phi * (0.5 - grasp.ANGLE_TOLERANCE) ** 2)


def test_in_hand_needs_the_target_between_the_fingers() -> None:
    world = World(make_scene("clutter", 1))
    x0 = world.get_state()
    assert grasp.in_hand(world, world.with_poses(x0, gripper=_hand_pose(world)))
    assert not grasp.in_hand(world, world.with_poses(x0, gripper=_hand_pose(world, extra=0.1)))
    assert not grasp.in_hand(world, x0)  # the start
    beside = _hand_pose(world)
    beside[0] += 0.1  # the target outside the 0.075 m opening
    assert not grasp.in_hand(world, world.with_poses(x0, gripper=beside))


def test_candidates_drive_straight_at_the_target() -> None:
    world = World(make_scene("clutter", 2))
    x0 = world.get_state()
    waypoints, facing = world.task.path(world, x0)
    target = np.array(world.scene.target.pose[:2])
    assert waypoints[-1] + facing * grasp.hand_offset(world) == pytest.approx(target)
    cfg = PlannerConfig()
    for seq in get_action_sequences(world, x0, cfg.n_min, cfg.n_max, cfg.n_candidates, cfg.dt,
                                    (waypoints, facing)):
        travel = seq[:, :2].sum(axis=0) * cfg.dt
        assert travel == pytest.approx(waypoints[-1] - waypoints[0])
        assert np.all(seq[:, 3] == 0.0)  # the fingers stay open on the way


def test_closing_on_the_target_holds_it_and_on_nothing_misses() -> None:
    scene = _lone_target_scene()
    cfg = PlannerConfig()
    ex = Executor(scene, cfg, 0.0, np.random.default_rng(0))
    touching = scene.gripper.palm[1] + scene.target.size[0] + 0.002 - grasp.hand_offset(ex.world)
    ex.state = ex.world.with_poses(ex.state, gripper=_hand_pose(ex.world, extra=touching))
    assert ready(ex.world, ex.state)
    seconds = ex.final_step(*ex.world.task.final_step(ex.world, cfg))
    assert seconds == pytest.approx(grasp.close_duration(ex.world, cfg.max_finger_speed))
    opening = ex.world.gripper_pose(ex.state)[3]
    assert grasp.MIN_HELD_OPENING < opening < scene.gripper.max_opening
    assert final_verdict(ex.world, Observation(ex.state)) == "success"
    ex.state = ex.world.with_poses(ex.world.get_state(), gripper=_hand_pose(ex.world, extra=0.3))
    ex.final_step(*ex.world.task.final_step(ex.world, cfg))
    assert ex.world.gripper_pose(ex.state)[3] < grasp.MIN_HELD_OPENING
    assert final_verdict(ex.world, Observation(ex.state)) == "grasp_missed"
    ex.close()


def test_tampc_grasps_a_lone_target() -> None:
    r = run_episode(_lone_target_scene(), "tampc", 0.075, 0)
    assert r.success and r.failure is None, r
    assert r.scenario == "clutter" and r.final_goal_distance_m < 0.05
    assert r.execution_time_s > r.n_actions * (PlannerConfig().dt + PlannerConfig().t_rest)


def _seg_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    t = np.clip((p - a) @ (b - a) / max((b - a) @ (b - a), 1e-12), 0.0, 1.0)
    return float(np.linalg.norm(p - (a + t * (b - a))))


def test_the_approach_steps_round_an_obstacle_in_the_hands_way() -> None:
    lone = _lone_target_scene(0)
    world = World(lone)
    waypoints, _ = world.task.path(world, world.get_state())
    assert len(waypoints) == 2  # a clear way: straight at the target
    obstacle = dataclasses.replace(make_scene("clutter", 0).objects[1], pose=(0.02, -0.15, 0.0))
    world = World(dataclasses.replace(lone, objects=(lone.target, obstacle)))
    waypoints, facing = world.task.path(world, world.get_state())
    assert len(waypoints) == 4
    assert waypoints[-1] + facing * grasp.hand_offset(world) == pytest.approx([0.0, 0.0])
    # the hand passes beside the obstacle instead of scooping it
    clear = grasp.half_width(world) + obstacle.footprint_radius
    assert _seg_distance(np.array(obstacle.pose[:2]), waypoints[1], waypoints[2]) >= clear
