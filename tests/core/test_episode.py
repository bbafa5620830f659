"""Closed-loop episodes in-process: outcomes, determinism, accounting."""

from __future__ import annotations

import numpy as np

from tamp_planner.config import PlannerConfig
from tamp_planner.episode import MAX_SETTLE_S, dropped_objects, run_episode
from tamp_planner.scenarios import make_scene
from tamp_planner.world import World


def test_tampc_pushes_a_low_accuracy_object_home_in_a_few_fast_actions() -> None:
    r = run_episode(make_scene("push-low", 1), "tampc", 0.075, 1)
    assert r.success and r.failure is None
    assert r.n_actions <= 3
    assert max(r.action_speeds) > 0.2
    # execution is the simulated actions: dt and t_rest each, and at most MAX_SETTLE_S more
    per_action = PlannerConfig().dt + PlannerConfig().t_rest
    assert r.n_actions * per_action <= r.execution_time_s <= r.n_actions * (
        per_action + MAX_SETTLE_S)
    assert len(r.decision_times_s) == r.n_actions and r.final_goal_distance_m == 0.0


def test_same_seed_same_episode() -> None:
    scene = make_scene("push-high", 3)
    a = run_episode(scene, "tampc", 0.075, 3)
    b = run_episode(scene, "tampc", 0.075, 3)
    assert a.action_speeds == b.action_speeds
    assert (a.success, a.failure, a.n_actions) == (b.success, b.failure, b.n_actions)
    c = run_episode(scene, "tampc", 0.075, 4)
    assert c.action_speeds != a.action_speeds


def test_timeout_is_a_failure() -> None:
    r = run_episode(make_scene("push-low", 1), "mpc", 0.0, 1, time_limit_s=2.0)
    assert not r.success and r.failure == "timeout"
    assert r.total_time_s >= 2.0


def test_reaching_the_goal_after_the_limit_is_a_timeout() -> None:
    fast = run_episode(make_scene("push-low", 1), "tampc", 0.075, 1)
    assert fast.success and fast.n_actions == 1
    late = run_episode(make_scene("push-low", 1), "tampc", 0.075, 1, time_limit_s=0.5)
    assert not late.success and late.failure == "timeout" and late.n_actions == 1
    assert late.final_goal_distance_m == 0.0  # at the goal, but too late


def test_dropped_and_goal_checks() -> None:
    world = World(make_scene("push-high", 0))
    x0 = world.get_state()
    assert dropped_objects(world, x0) == []
    assert dropped_objects(world, world.with_poses(x0, objects=[[0.2, 0.0, 0.0]])) == [
        "object"]
    fallen = x0.copy()
    fallen[world.index.qpos0 + world.index.obj_qpos[0] + 2] = -0.3
    assert dropped_objects(world, fallen) == ["object"]
    done = world.with_poses(x0, objects=[[0.0, 0.15, 0.0]])
    assert world.task.goal_distance(world, done) == 0.0
    assert np.isclose(world.task.goal_distance(world, world.with_poses(
        x0, objects=[[0.0, 0.0, 0.0]])), 0.15 - 0.04)
