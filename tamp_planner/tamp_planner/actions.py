"""Alg. 2: candidate action sequences with n^k actions at constant speed along a push path.

An action is a gripper velocity u = [vx, vy, yaw_rate, finger_rate] held for dt seconds.

The paper's candidates are straight lines at constant velocity to the goal, and it notes
that other velocity profiles could be used. We keep the straight line whenever the
gripper is behind the target (the usual case), and otherwise go round the target on the
gripper's own side first: to beside it, then behind it, then on to the goal. Without this
the optimizer, seeded with a line that misses the target, could circle a displaced object
for minutes. Along the path the gripper turns at a constant rate to face the push.

On a table made of several rectangles (Fig. 8's L) the goal may be out of straight sight.
The target's route then runs through corner waypoints, the centres where two rectangles
overlap (the shortest chain of straight legs that stay in the safe zone), and the gripper
path pushes leg by leg, going round the target at each corner to push the next leg. The
push direction, which the gripper turns to face, is then the first leg's. On a single
rectangle every goal is in sight and the path is the straight line above.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .commands import NU

if TYPE_CHECKING:
    from .scene import Table
    from .world import World

#: Extra clearance (m) when the path goes round the target. chosen.
CLEARANCE = 0.02
#: Clearance (m) inside the safe zone that a push must keep to head straight for the goal;
#: closer to the edge of a union of rectangles (an L's inner corner) it goes by a corner
#: waypoint. chosen: on push-L's 0.25 m arms only the middle 5 cm of the 15 cm safe zone
#: sees round the corner, so a push does not skim the inner corner. 0 and 0.025 (tried) gave
#: TAMPC the same 5 of 6 successes on push-L seeds 0-5 at medium (with 0.3 m arms).
ROUTE_CLEARANCE = 0.05
#: Spacing (m) of the points where a straight push is checked against the safe zone, and
#: the distance (m) at which the target has reached a corner waypoint. chosen.
SIGHT_STEP, REACHED = 0.01, 0.001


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


def unit(v: np.ndarray) -> np.ndarray:
    """v (2,) scaled to length 1; +y for a zero vector."""
    dist = float(np.linalg.norm(v))
    return v / dist if dist > 1e-9 else np.array([0.0, 1.0])


def _in_sight(world: World, a: np.ndarray, b: np.ndarray) -> bool:
    """True if the segment a-b (2,) goes no further outside the safe zone shrunk by
    ROUTE_CLEARANCE than its ends do. Always true on one rectangle: it is convex."""
    table = world.scene.table
    if len(table.rects) == 1:
        return True
    n = max(2, math.ceil(float(np.linalg.norm(b - a)) / SIGHT_STEP) + 1)
    points = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
    d = table.distance_outside(points, world.scene.safe_margin + ROUTE_CLEARANCE)
    return bool(d.max() <= max(d[0], d[-1]) + 1e-9)


def corner_waypoints(table: Table) -> list[np.ndarray]:
    """Centres (2,) of the overlaps of every two of the table's rectangles (m)."""
    corners = []
    for i, r in enumerate(table.rects):
        for s in table.rects[i + 1:]:
            lo = np.maximum(np.subtract(r.center, np.divide(r.size, 2)),
                            np.subtract(s.center, np.divide(s.size, 2)))
            hi = np.minimum(np.add(r.center, np.divide(r.size, 2)),
                            np.add(s.center, np.divide(s.size, 2)))
            if np.all(hi > lo):
                corners.append((lo + hi) / 2)
    return corners


def _shortest_chain(world: World, nodes: list[np.ndarray]) -> list[int]:
    """Indices of the shortest chain of in-sight segments from nodes[0] to nodes[-1]
    (Dijkstra over the few nodes); [0, last] if there is none."""
    n = len(nodes)
    dist, prev, done = np.full(n, np.inf), [0] * n, np.zeros(n, dtype=bool)
    dist[0] = 0.0
    while True:
        i = int(np.argmin(np.where(done, np.inf, dist)))
        if done[i] or not np.isfinite(dist[i]) or i == n - 1:
            break
        done[i] = True
        for j in np.flatnonzero(~done):
            step = dist[i] + float(np.linalg.norm(nodes[j] - nodes[i]))
            if step < dist[j] and _in_sight(world, nodes[i], nodes[j]):
                dist[j], prev[j] = step, i
    if not np.isfinite(dist[-1]):
        return [0, n - 1]
    chain = [n - 1]
    while chain[-1] != 0:
        chain.append(prev[chain[-1]])
    return chain[::-1]


def push_route(world: World, state: np.ndarray) -> np.ndarray:
    """Points (m, 2) the target's centre is pushed through (m, table frame): from where it
    is straight to the goal centre when in sight, else by the shortest chain of corner
    waypoints (the centres where two table rectangles overlap), e.g. round an L's corner."""
    obj = world.object_poses(state)[world.target_index][:2]
    goal = np.array(world.scene.goal.center, dtype=float)
    if _in_sight(world, obj, goal):
        return np.stack([obj, goal])
    corners = [c for c in corner_waypoints(world.scene.table)
               if np.linalg.norm(c - obj) > REACHED]
    nodes = [obj, *corners, goal]
    return np.stack([nodes[i] for i in _shortest_chain(world, nodes)])


def recovery_route(world: World, state: np.ndarray) -> np.ndarray | None:
    """Points (3, 2) that push the target back into the safe zone before the goal (m,
    table frame), where its centre is in the margin: from where it is, at 45 degrees to
    the centre line of its table rectangle (the long axis) towards the goal, to that line,
    then to the goal. None where the target is in the safe zone, the goal is no further
    along that line than the recovery point, or the point or the goal is out of sight."""
    scene = world.scene
    obj = world.object_poses(state)[world.target_index][:2]
    if float(scene.table.distance_outside(obj, scene.safe_margin)) <= 0.0:
        return None
    goal = np.array(scene.goal.center, dtype=float)
    rect = min(scene.table.rects, key=lambda r: float(r.distance_outside(obj)))  # it is on
    center, half = np.array(rect.center, dtype=float), np.array(rect.size) / 2.0
    a = int(np.argmax(half))  # the long axis
    s = 1 - a
    toward = 1.0 if goal[a] >= obj[a] else -1.0
    point = obj.copy()
    point[s] = center[s]
    point[a] = obj[a] + toward * abs(obj[s] - center[s])
    if toward * (goal[a] - point[a]) <= 0.0:
        return None
    if float(scene.table.distance_outside(point, scene.safe_margin)) > 0.0:
        return None
    if not (_in_sight(world, obj, point) and _in_sight(world, point, goal)):
        return None
    return np.stack([obj, point, goal])


def _push_leg(world: World, grip: np.ndarray, start: np.ndarray, yaw: float,
              end: np.ndarray) -> np.ndarray:
    """Waypoints (k, 2) of one leg: the gripper, from `grip`, pushes the target (centre
    `start`, yaw in rad) straight to `end`, going round it first unless it is behind it (m)."""
    d = unit(end - start)
    side_dir = np.array([-d[1], d[0]])
    along_ext = object_extent(world, world.target_index, _rotate(d, -yaw))
    side_ext = object_extent(world, world.target_index, _rotate(side_dir, -yaw))
    standoff = along_ext + world.scene.gripper.reach
    rel = grip - start
    along, lateral = float(rel @ d), float(rel @ side_dir)
    if along <= -0.5 * standoff and abs(lateral) <= side_ext:
        # behind the target: the paper's straight line, keeping the present offset if the
        # target sits closer (between the fingers) than the contact standoff
        return np.stack([grip, end - d * min(standoff, -along)])
    if along <= -standoff:
        # behind the contact line but off to one side: straight in behind the target. Going
        # round it from here stepped out sideways and back, and the first of a few actions
        # came out near zero, which TAMPC then chose again and again
        return np.stack([grip, start - d * standoff, end - d * standoff])
    clear = side_ext + world.scene.gripper.palm[0] + CLEARANCE
    side = 1.0 if lateral >= 0 else -1.0
    waypoints = [grip]
    if abs(lateral) < clear:
        waypoints.append(start + side_dir * side * clear + d * max(along, -standoff))
    waypoints += [start + side_dir * side * clear - d * standoff, start - d * standoff,
                  end - d * standoff]
    return np.stack(waypoints)


def push_path(world: World, state: np.ndarray, route: np.ndarray | None = None) -> np.ndarray:
    """Waypoints (k, 2) of the gripper's push path, from where it is to where it would
    touch the target sitting on the goal centre (m, table frame). It follows the target's
    route (default: `push_route`) leg by leg; at a corner waypoint it goes round the target
    to push the next leg."""
    yaw = float(world.object_poses(state)[world.target_index][2])
    route = push_route(world, state) if route is None else route
    path = [world.gripper_pose(state)[:2]]
    for start, end in zip(route[:-1], route[1:], strict=True):
        path.extend(_push_leg(world, path[-1], start, yaw, end)[1:])
    return np.stack(path)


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


def _yaw_rate(world: World, state: np.ndarray, facing: np.ndarray, duration: float) -> float:
    """Constant yaw rate (rad/s) turning the gripper to face `facing` within duration (s)."""
    yaw = float(world.gripper_pose(state)[2])
    turn = math.remainder(facing_yaw(facing) - yaw, math.tau)
    return turn / duration


Path = tuple[np.ndarray, np.ndarray]  #: waypoints (k, 2) (m) and the facing direction (2,)


def straight_line(world: World, state: np.ndarray, n: int, dt: float, path: Path
                  ) -> np.ndarray:
    """(n, NU) constant-speed velocities along the task's path (`Task.path`) in n actions of
    dt, turning the gripper to face the push (or the target)."""
    waypoints, facing = path
    u = np.zeros((n, NU))
    u[:, :2] = along_path(waypoints, n, dt)
    u[:, 2] = _yaw_rate(world, state, facing, n * dt)
    u[:, 3] = _opening_rate(world, state, n * dt)
    return u


def _opening_rate(world: World, state: np.ndarray, duration: float) -> float:
    """Finger rate (m/s) that opens the hand fully within duration (s); 0 when open."""
    g = world.scene.gripper
    return max(g.max_opening - float(world.gripper_pose(state)[3]), 0.0) / duration


def get_action_sequences(world: World, state: np.ndarray, n_min: int, n_max: int,
                         n_candidates: int, dt: float, path: Path) -> list[np.ndarray]:
    """Alg. 2: N sequences from n_min to n_max actions along the task's path, fastest
    first. Each is (n^k, NU)."""
    return [straight_line(world, state, n_actions(k, n_min, n_max, n_candidates), dt, path)
            for k in range(n_candidates)]


def quasi_static_sequence(world: World, state: np.ndarray, speed: float, horizon: int,
                          dt: float, path: Path) -> np.ndarray:
    """MPC's initial sequence (Sec. 7): the task's path at the quasi-static speed, in as
    many actions as cover it (horizon 0), or at most `horizon` actions; a little slower
    than `speed` where the path does not divide into whole actions."""
    waypoints, facing = path
    length = float(np.linalg.norm(np.diff(waypoints, axis=0), axis=1).sum())
    n_full = max(1, math.ceil(length / (speed * dt)))
    n = n_full if horizon == 0 else int(min(horizon, n_full))
    u = np.zeros((n, NU))
    u[:, :2] = along_path(waypoints, n, dt, speed)
    u[:, 2] = _yaw_rate(world, state, facing, n_full * dt)
    u[:, 3] = _opening_rate(world, state, n_full * dt)
    return u
