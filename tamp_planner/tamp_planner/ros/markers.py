"""Messages the planner node publishes: /tamp/plan markers and the /tamp/status array.

/tamp/plan (visualization_msgs/MarkerArray, frame `table`), namespaces:
  goal        the goal circle (cylinder)
  candidates  one line strip per optimized candidate: the gripper's path over its actions
              (the chosen one green, the others grey)
  objects     the target's predicted path under each candidate
  chosen      an arrow: the chosen action's gripper displacement over dt
  samples     the stochastic next positions of the target, per candidate (spheres)
/tamp/status (diagnostic_msgs/DiagnosticArray): one status `tamp_planner` whose message is
the state (waiting, running, success, failed) and whose values carry the reason, chosen
speed (m/s), decision time (s), actions so far, planning time (s), every decision time so
far (comma-separated, s) and elapsed time (s).
"""

from __future__ import annotations

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from ..config import PlannerConfig
from ..planners import Decision
from ..topics import PLANNER_STATUS
from ..world import World
from .interface import FRAME

_GREEN = ColorRGBA(r=0.1, g=0.8, b=0.2, a=1.0)
_GREY = ColorRGBA(r=0.6, g=0.6, b=0.6, a=0.7)
_BLUE = ColorRGBA(r=0.2, g=0.4, b=0.9, a=0.8)
_RED = ColorRGBA(r=0.9, g=0.1, b=0.1, a=0.35)
_LEVELS = {"waiting": DiagnosticStatus.WARN, "running": DiagnosticStatus.OK,
           "success": DiagnosticStatus.OK, "failed": DiagnosticStatus.ERROR}


def _marker(ns: str, mid: int, kind: int, stamp, color: ColorRGBA) -> Marker:
    m = Marker()
    m.header.frame_id = FRAME
    m.header.stamp = stamp
    m.ns, m.id, m.type, m.action = ns, mid, kind, Marker.ADD
    m.pose.orientation.w = 1.0
    m.color = color
    return m


def _points(xy: np.ndarray, z: float) -> list[Point]:
    return [Point(x=float(x), y=float(y), z=z) for x, y in xy]


def plan_markers(world: World, state: np.ndarray, decision: Decision, cfg: PlannerConfig,
                 stamp) -> MarkerArray:
    """The /tamp/plan markers of one decision made from `state`."""
    out = MarkerArray()
    if world.scene.goal is not None:  # push tasks; a clutter target is marked by its body
        goal = _marker("goal", 0, Marker.CYLINDER, stamp, _RED)
        goal.pose.position.x, goal.pose.position.y = map(float, world.scene.goal.center)
        goal.scale.x = goal.scale.y = 2 * world.scene.goal.radius
        goal.scale.z = 0.002
        out.markers.append(goal)
    opt = decision.candidates
    for i, n in enumerate(opt.lengths):
        color = _GREEN if i == decision.chosen else _GREY
        path = _marker("candidates", i, Marker.LINE_STRIP, stamp, color)
        path.scale.x = 0.004
        path.points = _points(world.gripper_pose(opt.boundaries[i, : n + 1])[:, :2], 0.03)
        out.markers.append(path)
        obj = _marker("objects", i, Marker.LINE_STRIP, stamp, color)
        obj.scale.x = 0.002
        traj = world.object_positions(opt.boundaries[i, : n + 1])[:, world.target_index, :2]
        obj.points = _points(traj, 0.01)
        out.markers.append(obj)
        if decision.samples.shape[1]:
            samples = _marker("samples", i, Marker.SPHERE_LIST, stamp,
                              _GREEN if i == decision.chosen else _BLUE)
            samples.scale.x = samples.scale.y = samples.scale.z = 0.01
            xy = world.object_positions(decision.samples[i])[:, world.target_index, :2]
            samples.points = _points(xy, 0.02)
            out.markers.append(samples)
    arrow = _marker("chosen", 0, Marker.ARROW, stamp, _GREEN)
    start = world.gripper_pose(state)[:2]
    arrow.points = _points(np.stack([start, start + decision.action[:2] * cfg.dt]), 0.04)
    arrow.scale.x, arrow.scale.y, arrow.scale.z = 0.01, 0.02, 0.02
    out.markers.append(arrow)
    return out


def status_msg(status: dict, stamp) -> DiagnosticArray:
    """/tamp/status from a dict with at least 'state'; other keys become values."""
    msg = DiagnosticArray()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME
    s = DiagnosticStatus(name=PLANNER_STATUS, hardware_id=PLANNER_STATUS)
    s.level = _LEVELS.get(str(status["state"]), DiagnosticStatus.WARN)
    s.message = str(status["state"])
    s.values = [KeyValue(key=str(k), value=_fmt(v)) for k, v in status.items()]
    msg.status = [s]
    return msg


def _fmt(value: object) -> str:
    if isinstance(value, float):
        return f"{value:.4f}"
    return str(value)


