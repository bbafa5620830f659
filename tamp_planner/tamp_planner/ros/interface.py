"""The stack's ROS 2 interface in one place: topic names, QoS, frames and message
conversions.

Shared by the planner node, the sim bridge, the UR5 driver, bringup and the recorder so
that they stay interchangeable (the topic table of docs/ros.md). This module
imports rclpy and message packages, so the planning core never imports it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

from geometry_msgs.msg import PoseStamped, TwistStamped
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)
from sensor_msgs.msg import JointState

from ..topics import (  # the names, frame and keys: one table, ROS-free (tamp_planner.topics)
    CLOCK,
    CMD_VEL,
    DIAGNOSTICS,
    FRAME,
    GRIPPER_CMD,
    JOINT_NAMES,
    JOINT_STATES,
    PLAN,
    SCENE,
    STATUS,
    TOOL_POSE,
    body_topic,
)

SENSOR_QOS: QoSProfile = qos_profile_sensor_data  #: best effort, keep last 5
#: What the planner (and bringup's supervisor) offers on /tamp/cmd_vel and /tamp/gripper_cmd:
#: reliable, volatile, keep last 50 (1 s at 50 Hz). chosen: Fast DDS publishes from a thread
#: of its own (runner.PUBLICATION_MODE), and a writer keeping only the last command lost the
#: ones that thread had not sent yet on a loaded machine (3 of 4 runs at --real-time-factor 3
#: beside two busy loops recorded under 20 of an action's 25 commands).
COMMAND_QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE,
                         history=HistoryPolicy.KEEP_LAST, durability=DurabilityPolicy.VOLATILE)
#: What the bridge and the driver subscribe with: the same, keep last 1 (they act on the
#: latest command; one that came late is not queued behind it).
LATEST_COMMAND_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                history=HistoryPolicy.KEEP_LAST,
                                durability=DurabilityPolicy.VOLATILE)
RELIABLE_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
#: /tamp/plan and /tamp/status: reliable and transient-local, so a late joiner (the recorder
#: subscribing as topics appear, a viewer) still gets the last messages. A volatile
#: reliable subscription matches it too.
LATCHED_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
CLOCK_QOS = QoSProfile(depth=10)  #: reliable; rclpy's /clock subscription is best effort


@dataclass(frozen=True)
class Topic:
    """One topic of the stack: name, message type and the QoS its publishers offer."""

    name: str
    type_name: str  #: e.g. geometry_msgs/msg/PoseStamped
    qos: QoSProfile
    publisher: str  #: who publishes it


#: The stack's fixed topics (docs/ros.md's topic table); the motion-capture topics of the
#: scene's bodies come on top (`stack_topics`).
FIXED_TOPICS = (
    Topic(TOOL_POSE, "geometry_msgs/msg/PoseStamped", SENSOR_QOS, "bridge or driver"),
    Topic(JOINT_STATES, "sensor_msgs/msg/JointState", SENSOR_QOS, "bridge or driver"),
    Topic(CMD_VEL, "geometry_msgs/msg/TwistStamped", COMMAND_QOS, "planner"),
    Topic(GRIPPER_CMD, "std_msgs/msg/Float64", COMMAND_QOS, "planner"),
    Topic(PLAN, "visualization_msgs/msg/MarkerArray", LATCHED_QOS, "planner"),
    Topic(STATUS, "diagnostic_msgs/msg/DiagnosticArray", LATCHED_QOS, "planner"),
    Topic(SCENE, "visualization_msgs/msg/MarkerArray", LATCHED_QOS, "planner"),
    Topic(CLOCK, "rosgraph_msgs/msg/Clock", CLOCK_QOS, "sim bridge off real time"),
    Topic(DIAGNOSTICS, "diagnostic_msgs/msg/DiagnosticArray", RELIABLE_QOS, "UR5 driver"),
)


def stack_topics(bodies: Iterable[str]) -> list[Topic]:
    """Every topic of a run of the stack on a scene whose rigid bodies are `bodies`."""
    poses = [Topic(body_topic(b), "geometry_msgs/msg/PoseStamped", SENSOR_QOS,
                   "bridge or driver") for b in bodies]
    return [*poses, *FIXED_TOPICS]


def planar_pose_msg(x: float, y: float, yaw: float, z: float, stamp, frame: str = FRAME
                    ) -> PoseStamped:
    """PoseStamped of a planar pose (m, m, rad) at height z (m); stamp: builtin Time."""
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.header.stamp = stamp
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = float(x), float(y), float(z)
    msg.pose.orientation.w = math.cos(yaw / 2)
    msg.pose.orientation.z = math.sin(yaw / 2)
    return msg


def pose_msg_to_planar(msg: PoseStamped) -> tuple[float, float, float]:
    """(x, y, yaw) of a PoseStamped; yaw about z from the quaternion (NaN stays NaN)."""
    p, q = msg.pose.position, msg.pose.orientation
    yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
    return float(p.x), float(p.y), yaw


#: Input checks (`pose_problem`, `stamp_problem`): a stamp further than this from the
#: receiver's clock (s) is refused, ahead or behind; 0 (unstamped) is taken as now. chosen:
#: the planner, the bridge and the driver run on one PC or on NTP-synchronised ones, and
#: motion capture is stale after 0.2 s anyway.
STAMP_TOLERANCE_S = 1.0
#: a position beyond this from the table origin (m) is not the cell's (1e30, a unit
#: mix-up), however far an object that fell off the table has fallen by then
MAX_POSITION_M = 1000.0
#: a quaternion whose norm is off 1 by more than this is refused (zero: not a rotation)
QUAT_NORM_TOLERANCE = 0.1


def stamp_problem(stamp, now_s: float, tolerance_s: float = STAMP_TOLERANCE_S) -> str | None:
    """Why a header stamp (builtin Time) cannot be of now (s, the receiver's clock), more
    than tolerance_s away, or None; an unset (zero) stamp passes."""
    t = stamp.sec + stamp.nanosec * 1e-9
    if t == 0.0:
        return None
    if t > now_s + tolerance_s:
        return f"stamped {t - now_s:.2f} s in the future (clocks out of sync?)"
    if t < now_s - tolerance_s:
        return f"stamped {now_s - t:.2f} s in the past"
    return None


def pose_problem(msg: PoseStamped, now_s: float) -> str | None:
    """Why a motion-capture or tool pose cannot be used, or None: a frame other than the
    table's, a stamp far from now, a position not finite or beyond MAX_POSITION_M, or an
    orientation that is not a unit quaternion."""
    if msg.header.frame_id not in ("", FRAME):
        return f"in frame {msg.header.frame_id!r}, expected {FRAME!r}"
    p, q = msg.pose.position, msg.pose.orientation
    position, quat = (p.x, p.y, p.z), (q.x, q.y, q.z, q.w)
    if not all(map(math.isfinite, (*position, *quat))):
        return "not finite"
    if max(map(abs, position)) > MAX_POSITION_M:
        return f"position {tuple(round(v, 2) for v in position)} m is off the cell"
    norm = math.sqrt(sum(v * v for v in quat))
    if abs(norm - 1.0) > QUAT_NORM_TOLERANCE:
        return f"orientation is not a rotation (quaternion norm {norm:.3g})"
    return stamp_problem(msg.header.stamp, now_s)


def twist_msg(vx: float, vy: float, wz: float, stamp, frame: str = FRAME) -> TwistStamped:
    """TwistStamped of a planar velocity command (m/s, m/s, rad/s)."""
    msg = TwistStamped()
    msg.header.frame_id = frame
    msg.header.stamp = stamp
    msg.twist.linear.x, msg.twist.linear.y, msg.twist.angular.z = float(vx), float(vy), float(wz)
    return msg


def joint_state_msg(values, velocities, stamp) -> JointState:
    """JointState of the planar gripper: positions and velocities in JOINT_NAMES order."""
    msg = JointState()
    msg.header.stamp = stamp
    msg.header.frame_id = FRAME
    msg.name = list(JOINT_NAMES)
    msg.position = [float(v) for v in values]
    msg.velocity = [float(v) for v in velocities]
    return msg
