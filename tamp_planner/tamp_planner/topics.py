"""The stack's topic names, frame and status keys, without rclpy.

One table for every reader and node: the ROS shell (`tamp_planner.ros.interface`, which
adds the QoS and the message conversions), and the readers of a recording that run
without ROS (snapshots, the recording check, `tamp calibrate`).
"""

from __future__ import annotations

from typing import Any

FRAME = "table"  #: every pose is in the table frame: origin at the top's centre, z up
TOOL_POSE = "/ur5/tool_pose"
JOINT_STATES = "/ur5/joint_states"
CMD_VEL = "/tamp/cmd_vel"
GRIPPER_CMD = "/tamp/gripper_cmd"
PLAN = "/tamp/plan"
STATUS = "/tamp/status"
SCENE = "/tamp/scene"
CLOCK = "/clock"
DIAGNOSTICS = "/ur5/diagnostics"
#: JointState names of the planar gripper (m, m, rad, m)
JOINT_NAMES = ("planar_x", "planar_y", "planar_yaw", "fingers")
PLANNER_STATUS = "tamp_planner"  #: the DiagnosticStatus name of the planner's /tamp/status
FINAL = ("success", "failed")  #: /tamp/status states that end a run


def body_topic(name: str) -> str:
    """Motion-capture topic of a rigid body: /optitrack/<name>/pose."""
    return f"/optitrack/{name}/pose"


def status_values(msg: Any) -> dict[str, str]:
    """The planner's key-value pairs of a /tamp/status message (a DiagnosticArray, from
    rclpy or decoded from a recording); {} if it holds no planner status."""
    for status in msg.status:
        if status.name == PLANNER_STATUS:
            return {kv.key: kv.value for kv in status.values}
    return {}
