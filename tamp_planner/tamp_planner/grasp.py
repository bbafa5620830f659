"""Grasping in clutter (Sec. 6 and 8.2): the hand's fixed point, the grasp terminal cost
L_f = d_T^2 + w_phi*phi_T^2 (Fig. 5), the approach path of the candidates, and the tests
that a target is in the hand and held.

Gripper frame: origin at the palm's centre, forward along local +y, x across the fingers.
The fixed point of Fig. 5 (the "hand point") lies between the fingers, half way along them.
d_T is measured from it; phi_T, the angle between the gripper's forward direction and the
target, is measured from the palm's centre, so that it stays defined when the target sits
at the hand point (for a target ahead of the hand the two differ by a few degrees).

L_f is zero once the target is within HAND_TOLERANCE of the hand point and ANGLE_TOLERANCE
of straight ahead, as the push cost is zero inside the goal circle: a resting target
cannot reach the hand point exactly (the palm keeps it 0-2 cm beyond), and with a zero
the optimizer can stop early at C_thresh.

The grasp itself is not planned: once the target rests in the hand region, the episode
closes the fingers at the finger speed limit (`close_action`) and judges the hold
(`holds`) from the finger opening and the target's pose, which a real robot observes too.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .commands import NU

if TYPE_CHECKING:
    from .world import World

#: Distance (m) and angle (rad) within which L_f is zero. chosen: a target touching the palm
#: sits 0-2 cm past the hand point; 0.15 rad keeps it well inside the 0.15 m opening.
HAND_TOLERANCE, ANGLE_TOLERANCE = 0.025, 0.15
#: Clearance (m) between an obstacle's footprint and the hand's side when the approach
#: goes round it. chosen.
DETOUR_CLEARANCE = 0.02
#: Opening (m per finger) below which closed fingers hold nothing. chosen: well under the
#: smallest target's half-width (0.04 m).
MIN_HELD_OPENING = 0.01
#: Slack (m) between the closed fingers and the target's half-width across the hand: more
#: than this and the fingers were stopped by something else. chosen.
HOLD_SLACK = 0.012


def hand_offset(world: World) -> float:
    """Distance (m) from the palm's centre to the hand point along the forward axis."""
    g = world.scene.gripper
    return g.palm[1] + g.finger[1]


def to_gripper_frame(world: World, states: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Table-frame points (..., 2) in the gripper frame of states (..., nstate)."""
    g = world.gripper_pose(states)
    rel = xy - g[..., :2]
    c, s = np.cos(g[..., 2]), np.sin(g[..., 2])
    return np.stack([c * rel[..., 0] + s * rel[..., 1], -s * rel[..., 0] + c * rel[..., 1]],
                    axis=-1)


def target_local(world: World, states: np.ndarray) -> np.ndarray:
    """(..., 2) the target's centre in the gripper frame (m)."""
    xy = world.object_positions(states)[..., world.target_index, :2]
    return to_gripper_frame(world, states, xy)


def grasp_errors(world: World, states: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(d_T (m), phi_T (rad)) of Fig. 5 for states (..., nstate); each (...,)."""
    local = target_local(world, states)
    d_t = np.hypot(local[..., 0], local[..., 1] - hand_offset(world))
    phi_t = np.abs(np.arctan2(local[..., 0], local[..., 1]))
    return d_t, phi_t


def grasp_terminal(world: World, states: np.ndarray, w_phi: float) -> np.ndarray:
    """L_f = d_T^2 + w_phi*phi_T^2 for states (..., nstate) -> (...,), each error counted
    beyond its tolerance."""
    d_t, phi_t = grasp_errors(world, states)
    d_t, phi_t = np.maximum(d_t - HAND_TOLERANCE, 0.0), np.maximum(phi_t - ANGLE_TOLERANCE, 0.0)
    return d_t**2 + w_phi * phi_t**2


def in_hand(world: World, state: np.ndarray) -> bool:
    """The target's centre lies between the open fingers: across, within the opening;
    along, between the palm's front face and HAND_TOLERANCE past the hand point (where L_f
    is zero). A centre nearer the fingertips was squeezed out forward by the closing
    fingers (5 of 20 grasps missed when the fingertips were the limit)."""
    g = world.scene.gripper
    lx, ly = target_local(world, state)
    opening = float(world.gripper_pose(state)[3])
    return bool(abs(lx) <= opening and g.palm[1] <= ly <= hand_offset(world) + HAND_TOLERANCE)


def target_half_width(world: World, state: np.ndarray) -> float:
    """Half-extent (m) of the target's footprint across the hand (the gripper's local x)."""
    obj = world.scene.target
    if obj.shape == "cylinder":
        return obj.size[0]
    rel = float(world.object_poses(state)[world.target_index, 2] - world.gripper_pose(state)[2])
    return abs(obj.size[0] * math.cos(rel)) + abs(obj.size[1] * math.sin(rel))


def holds(world: World, state: np.ndarray) -> bool:
    """After closing: the fingers stopped on the target (an opening near its half-width,
    not closed on nothing nor stopped wider by another object) with it still in the hand."""
    g = world.scene.gripper
    lx, ly = target_local(world, state)
    opening = float(world.gripper_pose(state)[3])
    width = target_half_width(world, state)
    return bool(MIN_HELD_OPENING <= opening <= width + HOLD_SLACK
                and abs(lx) <= opening + g.finger[0] and g.palm[1] - 0.005 <= ly <= g.reach)


def close_action(finger_speed: float) -> np.ndarray:
    """(NU,) the grasp: fingers closing at finger_speed (m/s), the arm still."""
    u = np.zeros(NU)
    u[3] = -abs(finger_speed)
    return u


def close_duration(world: World, finger_speed: float) -> float:
    """Time (s) to close the fingers fully from the scene's opening, plus 0.2 s to squeeze."""
    return world.scene.gripper.max_opening / abs(finger_speed) + 0.2


def half_width(world: World) -> float:
    """Half-width (m) of the open hand across its forward axis: palm or outer finger faces."""
    g = world.scene.gripper
    return max(g.palm[0], g.max_opening + 2 * g.finger[0])


def first_blocker(world: World, state: np.ndarray, start: np.ndarray,
                  d: np.ndarray, length: float) -> tuple[float, float, float] | None:
    """The nearest other object whose footprint the hand would sweep going `length` m from
    `start` along unit d: (along, lateral, radius) in m, or None if the way is clear."""
    rel = world.object_positions(state)[:, :2] - start
    along, lateral = rel @ d, rel @ np.array([-d[1], d[0]])
    best = None
    for i, r in enumerate(world.footprint_radius):
        if (i != world.target_index and 0.0 < along[i] < length
                and abs(lateral[i]) < half_width(world) + r
                and (best is None or along[i] < best[0])):
            best = (float(along[i]), float(lateral[i]), float(r))
    return best


def approach_path(world: World, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The candidates' path: waypoints (k, 2) from the gripper to where the hand point meets
    the target's centre, and the unit direction (2,) the gripper should face at its end.

    Sec. 6 drives straight at the target. When another object lies in the hand's way, the
    path first steps aside so that the hand passes it with DETOUR_CLEARANCE, then drives
    at the target from beside it: scooped into the hand, an obstacle is pushed on into the
    target (and, near an edge, the target off the table)."""
    grip = world.gripper_pose(state)[:2]
    target = world.object_positions(state)[world.target_index, :2]
    dist = float(np.linalg.norm(target - grip))
    if dist < 1e-9:
        yaw = float(world.gripper_pose(state)[2])
        return np.stack([grip, grip]), np.array([-math.sin(yaw), math.cos(yaw)])
    d = (target - grip) / dist
    waypoints = [grip]
    blocker = first_blocker(world, state, grip, d, dist - hand_offset(world))
    if blocker is not None:
        along, lateral, r = blocker
        side = np.array([-d[1], d[0]])
        shift = lateral - math.copysign(half_width(world) + r + DETOUR_CLEARANCE, lateral)
        waypoints += [grip + side * shift + d * max(along - r - half_width(world), 0.0),
                      grip + side * shift + d * along]
    last = waypoints[-1]
    d_end = (target - last) / max(float(np.linalg.norm(target - last)), 1e-9)
    waypoints.append(target - d_end * hand_offset(world))
    return np.stack(waypoints), d_end
