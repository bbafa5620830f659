"""The /tamp/scene markers: the cell as the planner sees it, for a viewer (Foxglove, RViz).

/tamp/scene (visualization_msgs/MarkerArray, frame `table`), namespaces and ids (stable
from one call to the next, so each message replaces the last one's markers):
  table      id i: rectangle i of the table top (a CUBE, its top at z = 0)
  safe_zone  id i: rectangle i shrunk by the safe margin (a closed LINE_STRIP on the top)
  goal       id 0: the goal circle (a flat CYLINDER; push tasks only)
  objects    id i: object i of the scene (CUBE or CYLINDER), its name in `text`; the
             target green, the others their own colour or orange (as the MuJoCo world)
  gripper    id 0 palm, id 1 left finger, id 2 right finger (CUBEs)
"""

from __future__ import annotations

import math

import numpy as np
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from ..world import _GRIPPER_Z, _OBJECT_RGBA, _TARGET_RGBA, World
from .interface import FRAME

_TABLE = (0.75, 0.7, 0.6, 1.0)
_SAFE = (0.2, 0.4, 0.9, 0.9)
_GOAL = (0.9, 0.1, 0.1, 0.35)
_GRIPPER = (0.3, 0.3, 0.35, 1.0)
SAFE_LINE_WIDTH = 0.003  #: m
SAFE_Z = 0.001  #: m above the table top, so the lines are not hidden in it


def _marker(ns: str, mid: int, kind: int, stamp, rgba: tuple[float, ...],
            xyz: tuple[float, float, float] = (0.0, 0.0, 0.0), yaw: float = 0.0) -> Marker:
    """A marker in frame table at position xyz (m), turned by yaw (rad) about z."""
    m = Marker()
    m.header.frame_id = FRAME
    m.header.stamp = stamp
    m.ns, m.id, m.type, m.action = ns, mid, kind, Marker.ADD
    m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in xyz)
    m.pose.orientation.z, m.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    m.color = ColorRGBA(r=float(rgba[0]), g=float(rgba[1]), b=float(rgba[2]), a=float(rgba[3]))
    return m


def _scale(m: Marker, x: float, y: float, z: float) -> Marker:
    m.scale.x, m.scale.y, m.scale.z = float(x), float(y), float(z)
    return m


def _table(world: World, stamp) -> list[Marker]:
    """The table's rectangles (CUBEs) and the safe zone inside them (line strips)."""
    table, margin = world.scene.table, world.scene.safe_margin
    out = []
    for i, r in enumerate(table.rects):
        (cx, cy), (sx, sy) = r.center, r.size
        top = _marker("table", i, Marker.CUBE, stamp, _TABLE, (cx, cy, -table.thickness / 2))
        out.append(_scale(top, sx, sy, table.thickness))
        hx, hy = sx / 2 - margin, sy / 2 - margin
        safe = _scale(_marker("safe_zone", i, Marker.LINE_STRIP, stamp, _SAFE),
                      SAFE_LINE_WIDTH, 0.0, 0.0)
        corners = [(-1, -1), (1, -1), (1, 1), (-1, 1), (-1, -1)]
        safe.points = [Point(x=float(cx + a * hx), y=float(cy + b * hy), z=SAFE_Z)
                       for a, b in corners]
        out.append(safe)
    return out


def _objects(world: World, state: np.ndarray, stamp) -> list[Marker]:
    """Each object at its pose in `state`, sized as its spec, its name in `text`."""
    poses, heights = world.object_poses(state), world.object_positions(state)[:, 2]
    out = []
    for i, (obj, (x, y, yaw), z) in enumerate(zip(world.scene.objects, poses, heights,
                                                  strict=True)):
        rgba = _TARGET_RGBA if obj.target else (obj.rgba or _OBJECT_RGBA)
        if obj.shape == "box":
            m = _scale(_marker("objects", i, Marker.CUBE, stamp, rgba, (x, y, z), yaw),
                       *(2 * s for s in obj.size[:3]))
        else:
            r, h = obj.size[:2]
            m = _scale(_marker("objects", i, Marker.CYLINDER, stamp, rgba, (x, y, z), yaw),
                       2 * r, 2 * r, 2 * h)
        m.text = obj.name
        out.append(m)
    return out


def _gripper(world: World, state: np.ndarray, stamp) -> list[Marker]:
    """The palm and the two fingers, placed as world.py places them: the left (right)
    finger at local x = -(+)(finger[0] + opening), y = palm[1] + finger[1]. Both take the
    one opening of `gripper_pose` (the right joint follows the left through an equality;
    a state synced from /ur5/joint_states carries only that one)."""
    g = world.scene.gripper
    gx, gy, yaw, opening = (float(v) for v in world.gripper_pose(state))
    c, s = math.cos(yaw), math.sin(yaw)
    palm = _marker("gripper", 0, Marker.CUBE, stamp, _GRIPPER, (gx, gy, _GRIPPER_Z), yaw)
    out = [_scale(palm, *(2 * v for v in g.palm))]
    ly = g.palm[1] + g.finger[1]
    for mid, sign in ((1, -1.0), (2, 1.0)):
        lx = sign * (g.finger[0] + opening)
        xyz = (gx + c * lx - s * ly, gy + s * lx + c * ly, _GRIPPER_Z)
        finger = _marker("gripper", mid, Marker.CUBE, stamp, _GRIPPER, xyz, yaw)
        out.append(_scale(finger, *(2 * v for v in g.finger)))
    return out


def scene_markers(world: World, state: np.ndarray, stamp) -> MarkerArray:
    """The /tamp/scene markers of `world`'s scene with objects and gripper as in `state`
    (nstate,); stamp: builtin_interfaces Time."""
    out = MarkerArray()
    out.markers = _table(world, stamp)
    goal = world.scene.goal
    if goal is not None:
        disc = _marker("goal", 0, Marker.CYLINDER, stamp, _GOAL, (*goal.center, 0.0005))
        out.markers.append(_scale(disc, 2 * goal.radius, 2 * goal.radius, 0.001))
    out.markers += _objects(world, state, stamp) + _gripper(world, state, stamp)
    return out
