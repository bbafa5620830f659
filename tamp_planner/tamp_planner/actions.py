"""Alg. 2: candidate action sequences with n^k actions, straight-line constant velocity.

An action is a gripper velocity u = [vx, vy, yaw_rate, finger_rate] held for dt seconds.
"""

from __future__ import annotations

import math

import numpy as np

from .world import NU, World


def n_actions(k: int, n_min: int, n_max: int, n_candidates: int) -> int:
    """n^k = ceil((n_max - n_min) / (N - 1) * k) + n_min (Alg. 2, line 2)."""
    if n_candidates == 1:
        return n_min
    return math.ceil((n_max - n_min) / (n_candidates - 1) * k - 1e-9) + n_min


def object_extent(world: World, index: int, direction: np.ndarray) -> float:
    """Half-extent (m) of an object's footprint along a planar unit direction (its yaw 0)."""
    obj = world.scene.objects[index]
    if obj.shape == "cylinder":
        return obj.size[0]
    return abs(obj.size[0] * direction[0]) + abs(obj.size[1] * direction[1])


def push_line(world: World, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The gripper's straight path for a push: (start xy, end xy) in the table frame (m).

    The end is where the fingertips touch the target when the target sits on the goal's
    centre, approached along the target-to-goal direction.
    """
    grip = world.gripper_pose(state)[:2]
    obj = world.object_poses(state)[world.target_index]
    to_goal = np.array(world.scene.goal.center) - obj[:2]
    dist = float(np.linalg.norm(to_goal))
    direction = to_goal / dist if dist > 1e-9 else np.array([0.0, 1.0])
    local = _rotate(direction, -obj[2])
    standoff = object_extent(world, world.target_index, local) + world.scene.gripper.reach
    end = np.array(world.scene.goal.center) - direction * standoff
    return grip, end


def _rotate(v: np.ndarray, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def straight_line(world: World, state: np.ndarray, n: int, dt: float) -> np.ndarray:
    """(n, NU) constant velocity covering the task's straight path in n actions of dt."""
    start, end = push_line(world, state)
    u = np.zeros((n, NU))
    u[:, :2] = (end - start) / (n * dt)
    return u


def get_action_sequences(world: World, state: np.ndarray, n_min: int, n_max: int,
                         n_candidates: int, dt: float) -> list[np.ndarray]:
    """Alg. 2: N sequences from n_min to n_max actions, fastest first. Each is (n^k, NU)."""
    return [straight_line(world, state, n_actions(k, n_min, n_max, n_candidates), dt)
            for k in range(n_candidates)]


def quasi_static_sequence(world: World, state: np.ndarray, speed: float, horizon: int,
                          dt: float) -> np.ndarray:
    """MPC's initial sequence (Sec. 7): straight line at the quasi-static speed, at most
    `horizon` actions; fewer (and a little slower) when the path is shorter."""
    start, end = push_line(world, state)
    dist = float(np.linalg.norm(end - start))
    n = int(min(horizon, max(1, math.ceil(dist / (speed * dt)))))
    u = np.zeros((n, NU))
    if dist > 1e-9:
        u[:, :2] = (end - start) / dist * min(speed, dist / (n * dt))
    return u
