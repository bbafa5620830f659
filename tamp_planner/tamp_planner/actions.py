"""Alg. 2: candidate action sequences with n^k actions at constant speed along a push path.

An action is a gripper velocity u = [vx, vy, yaw_rate, finger_rate] held for dt seconds.

The paper's candidates are straight lines at constant velocity to the goal, and it notes
that other velocity profiles could be used. We keep the straight line whenever the
gripper is behind the target (the usual case), and otherwise go round the target on the
gripper's own side first: to beside it, then behind it, then on to the goal. Without this
the optimizer, seeded with a line that misses the target, could circle a displaced object
for minutes. Along the path the gripper turns at a constant rate to face the push.
"""

from __future__ import annotations

import math

import numpy as np

from .world import NU, World

#: Extra clearance (m) when the path goes round the target. chosen.
CLEARANCE = 0.02


def n_actions(k: int, n_min: int, n_max: int, n_candidates: int) -> int:
    """n^k = ceil((n_max - n_min) / (N - 1) * k) + n_min (Alg. 2, line 2)."""
    if n_candidates == 1:
        return n_min
    return math.ceil((n_max - n_min) / (n_candidates - 1) * k - 1e-9) + n_min


def object_extent(world: World, index: int, direction: np.ndarray) -> float:
    """Half-extent (m) of an object's footprint along a planar unit direction in its frame."""
    obj = world.scene.objects[index]
    if obj.shape == "cylinder":
        return obj.size[0]
    return abs(obj.size[0] * direction[0]) + abs(obj.size[1] * direction[1])


def _rotate(v: np.ndarray, angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1]])


def push_direction(world: World, state: np.ndarray) -> np.ndarray:
    """Unit vector from the target to the goal centre (table frame)."""
    obj = world.object_poses(state)[world.target_index]
    to_goal = np.array(world.scene.goal.center) - obj[:2]
    dist = float(np.linalg.norm(to_goal))
    return to_goal / dist if dist > 1e-9 else np.array([0.0, 1.0])


def push_path(world: World, state: np.ndarray) -> np.ndarray:
    """Waypoints (k, 2) of the gripper's push path, from where it is to where it would
    touch the target sitting on the goal centre (m, table frame)."""
    grip = world.gripper_pose(state)[:2]
    obj = world.object_poses(state)[world.target_index]
    d = push_direction(world, state)
    side_dir = np.array([-d[1], d[0]])
    along_ext = object_extent(world, world.target_index, _rotate(d, -obj[2]))
    side_ext = object_extent(world, world.target_index, _rotate(side_dir, -obj[2]))
    standoff = along_ext + world.scene.gripper.reach
    goal = np.array(world.scene.goal.center)
    rel = grip - obj[:2]
    along, lateral = float(rel @ d), float(rel @ side_dir)
    if along <= -0.5 * standoff and abs(lateral) <= side_ext:
        # behind the target: the paper's straight line, keeping the present offset if the
        # target sits closer (between the fingers) than the contact standoff
        return np.stack([grip, goal - d * min(standoff, -along)])
    end = goal - d * standoff
    clear = side_ext + world.scene.gripper.palm[0] + CLEARANCE
    side = 1.0 if lateral >= 0 else -1.0
    waypoints = [grip]
    if abs(lateral) < clear:
        waypoints.append(obj[:2] + side_dir * side * clear + d * max(along, -standoff))
    waypoints += [obj[:2] + side_dir * side * clear - d * standoff, obj[:2] - d * standoff, end]
    return np.stack(waypoints)


def along_path(waypoints: np.ndarray, n: int, dt: float,
               speed: float | None = None) -> np.ndarray:
    """(n, 2) velocities along a polyline in n actions of dt: at constant speed covering it
    exactly, or at `speed` (m/s) until its end."""
    seg = np.linalg.norm(np.diff(waypoints, axis=0), axis=1)
    total = float(seg.sum())
    if total < 1e-12:
        return np.zeros((n, 2))
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    if speed is None:
        s = np.linspace(0.0, total, n + 1)
    else:
        s = np.minimum(np.arange(n + 1) * speed * dt, total)
    points = np.stack([np.interp(s, cum, waypoints[:, i]) for i in range(2)], axis=1)
    return np.diff(points, axis=0) / dt


def facing_yaw(direction: np.ndarray) -> float:
    """Gripper yaw (rad) whose forward axis (local +y) points along a planar direction."""
    return math.atan2(-direction[0], direction[1])


def _yaw_rate(world: World, state: np.ndarray, duration: float) -> float:
    yaw = float(world.gripper_pose(state)[2])
    turn = math.remainder(facing_yaw(push_direction(world, state)) - yaw, math.tau)
    return turn / duration


def straight_line(world: World, state: np.ndarray, n: int, dt: float) -> np.ndarray:
    """(n, NU) constant-speed velocities along the push path in n actions of dt, turning
    the gripper to face the push."""
    u = np.zeros((n, NU))
    u[:, :2] = along_path(push_path(world, state), n, dt)
    u[:, 2] = _yaw_rate(world, state, n * dt)
    return u


def get_action_sequences(world: World, state: np.ndarray, n_min: int, n_max: int,
                         n_candidates: int, dt: float) -> list[np.ndarray]:
    """Alg. 2: N sequences from n_min to n_max actions, fastest first. Each is (n^k, NU)."""
    return [straight_line(world, state, n_actions(k, n_min, n_max, n_candidates), dt)
            for k in range(n_candidates)]


def quasi_static_sequence(world: World, state: np.ndarray, speed: float, horizon: int,
                          dt: float) -> np.ndarray:
    """MPC's initial sequence (Sec. 7): the push path at the quasi-static speed, at most
    `horizon` actions; fewer (and a little slower) when the path is shorter."""
    waypoints = push_path(world, state)
    length = float(np.linalg.norm(np.diff(waypoints, axis=0), axis=1).sum())
    n_full = max(1, math.ceil(length / (speed * dt)))
    n = int(min(horizon, n_full))
    u = np.zeros((n, NU))
    u[:, :2] = along_path(waypoints, n, dt, speed)
    u[:, 2] = _yaw_rate(world, state, n_full * dt)
    return u
