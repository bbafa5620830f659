"""Alg. 2: n^k from n_min to n_max, straight constant-velocity lines to the goal."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tamp_planner.actions import (
    facing_yaw,
    get_action_sequences,
    n_actions,
    push_path,
    quasi_static_sequence,
)
from tamp_planner.world import World


@pytest.mark.parametrize(("n_min", "n_max", "n"), [(1, 10, 5), (2, 4, 2), (1, 8, 4), (3, 3, 6)])
def test_n_k_matches_the_formula(n_min: int, n_max: int, n: int) -> None:
    counts = [n_actions(k, n_min, n_max, n) for k in range(n)]
    expected = [math.ceil((n_max - n_min) / (n - 1) * k) + n_min for k in range(n)]
    assert counts == expected
    assert counts[0] == n_min and counts[-1] == n_max


def test_paper_example_two_to_four_actions() -> None:
    # Fig. 2: N = 2, n_min = 2, n_max = 4 gives a fast (2) and a slow (4) sequence
    assert [n_actions(k, 2, 4, 2) for k in range(2)] == [2, 4]


def test_sequences_cover_the_same_line_at_different_speeds(push_low_world: World) -> None:
    x0 = push_low_world.get_state()
    dt = 0.5
    seqs = get_action_sequences(push_low_world, x0, 1, 10, 5, dt,
                                push_low_world.task.path(push_low_world, x0))
    path = push_path(push_low_world, x0)
    assert len(path) == 2  # the gripper starts behind the object: a straight line
    start, end = path
    speeds = []
    for u in seqs:
        np.testing.assert_allclose(u, np.broadcast_to(u[0], u.shape), atol=1e-12)  # constant
        np.testing.assert_allclose(start + u[:, :2].sum(0) * dt, end, atol=1e-12)
        assert np.all(u[:, 3] == 0)
        speeds.append(np.linalg.norm(u[0, :2]))
    assert speeds == sorted(speeds, reverse=True)
    # the line heads for the goal: the end lies short of the goal centre by the contact standoff
    goal = np.array(push_low_world.scene.goal.center)
    assert np.linalg.norm(end - goal) < 0.2 and end[1] < goal[1]


def test_quasi_static_sequence_keeps_the_speed(push_low_world: World) -> None:
    x0 = push_low_world.get_state()
    u = quasi_static_sequence(push_low_world, x0, 0.03, 10, 0.5,
                              push_low_world.task.path(push_low_world, x0))
    assert len(u) == 10
    np.testing.assert_allclose(np.linalg.norm(u[:, :2], axis=1), 0.03)


def test_a_gripper_beside_the_object_goes_round_it(push_high_world: World) -> None:
    w = push_high_world
    x0 = w.get_state()
    obj = w.object_poses(x0)[0]
    # gripper level with the object, to its right, facing sideways
    beside = w.with_poses(x0, gripper=[obj[0] + 0.15, obj[1], -1.5])
    path = push_path(w, beside)
    assert len(path) > 2
    d = np.array(w.scene.goal.center) - obj[:2]
    d /= np.linalg.norm(d)
    # it passes behind the object before heading for the goal, staying on its own side
    behind = [(p - obj[:2]) @ d for p in path[1:-1]]
    assert min(behind) < -0.05
    assert all(p[0] > obj[0] for p in path[1:-2])
    u = get_action_sequences(w, beside, 1, 10, 5, 0.5, w.task.path(w, beside))[-1]
    np.testing.assert_allclose(u[:, 2].sum() * 0.5, facing_yaw(d) - (-1.5), atol=1e-9)


def test_the_path_never_cuts_through_the_object(push_high_world: World) -> None:
    w = push_high_world
    x0 = w.get_state()
    obj = w.object_poses(x0)[0]
    radius = w.scene.objects[0].footprint_radius
    for angle in np.linspace(0, 2 * np.pi, 13)[:-1]:
        grip = obj[:2] + 0.2 * np.array([np.cos(angle), np.sin(angle)])
        state = w.with_poses(x0, gripper=[grip[0], grip[1], 0.0])
        path = push_path(w, state)
        for a, b in zip(path[:-2], path[1:-1], strict=True):  # every leg before the push
            t = np.clip((obj[:2] - a) @ (b - a) / max((b - a) @ (b - a), 1e-12), 0, 1)
            assert np.linalg.norm(a + t * (b - a) - obj[:2]) > radius, angle
