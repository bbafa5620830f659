"""ROS 2 node `tamp_ur5_driver`: the real UR5, Robotiq gripper and OptiTrack behind the sim
bridge's topics (docs/ros.md's topic table), so that the planner cannot tell them apart.

In: /tamp/cmd_vel (planar twist, table frame) and /tamp/gripper_cmd (finger velocity).
Out: /ur5/tool_pose and /ur5/joint_states at the controller rate, /optitrack/<name>/pose
for every Motive rigid body at the frame rate (all in the table frame, stamped with
capture time), and /ur5/diagnostics (diagnostic_msgs/DiagnosticArray: arm, gripper,
motion capture; 2 Hz and on every change).

Threads: the executor (callbacks only latch commands), the arm loop (arm.py, driving the
ur_rtde worker process at the controller rate), the gripper loop (robotiq.py) and the
motion-capture supervisor (mocap.py, with NatNet's own threads). Connection losses are
retried with back-off; a safety fault (protective stop, e-stop, robot not running, tool
away from its calibrated pose) stops the arm and ends the node with exit status 1, which
stops the run under bringup. Run:
  tamp-ur5-driver --ros-args -p robot_ip:=IP -p mocap_server:=IP -p scene_file:=FILE
                  -p calibration_file:=FILE
Bad parameters or calibration exit 2 with one line on stderr.
"""

from __future__ import annotations

import math
import sys
import threading
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, TwistStamped
from rclpy.node import Node
from rclpy.time import Time
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from tamp_planner.ros.interface import (
    CMD_VEL,
    DIAGNOSTICS,
    FRAME,
    GRIPPER_CMD,
    JOINT_STATES,
    LATEST_COMMAND_QOS,
    RELIABLE_QOS,
    SENSOR_QOS,
    TOOL_POSE,
    body_topic,
    joint_state_msg,
    planar_pose_msg,
    stamp_problem,
)
from tamp_planner.ros.runner import given_params, init_node, run_node

from .arm import ArmLoop, ArmOutputs
from .kinematics import ToolState
from .limits import ZERO
from .mocap import BodyPose, MocapStream
from .params import NODE_NAME, DriverParams, parse_params
from .robotiq import GripperLoop
from .runtime import ERROR, OK, Health, Latch

_WARN_PERIOD_S = 1.0


def _stamp(wall_s: float):
    return Time(nanoseconds=round(wall_s * 1e9)).to_msg()


class DriverNode(Node):
    """Thin ROS shell around the arm, gripper and motion-capture loops."""

    def __init__(self, stop: threading.Event) -> None:
        init_node(self, NODE_NAME)
        # every thread of the driver stays at raised priority, the motion capture's too: a
        # thread at normal priority, starved while it held the GIL, would hold the arm loop
        # back with it (priority.py, "One niceness per GIL")
        self.params: DriverParams = parse_params(given_params(self))
        p, cal = self.params, self.params.calibration
        self.twist, self.fingers = Latch(), Latch()
        self.health = {k: Health(k) for k in ("arm", "gripper", "mocap")}
        self._finger_state = (math.nan, 0.0)
        self._body_pubs: dict[str, object] = {}
        self._lock = threading.Lock()
        self.stop = stop
        self.arm = ArmLoop(cal, p.robot_ip, self.twist,
                           ArmOutputs(self._on_tool, self.publish_diagnostics), self.health["arm"])
        self.gripper = GripperLoop(cal.gripper, cal.limits, p.robot_ip, self.fingers,
                                   self._on_fingers, self.health["gripper"],
                                   self.publish_diagnostics)
        self.mocap = MocapStream(p.mocap_server, cal.mocap, cal.table_from_mocap,
                                 self._on_body, self.health["mocap"], self.publish_diagnostics)
        self._tool_pub = self.create_publisher(PoseStamped, TOOL_POSE, SENSOR_QOS)
        self._joint_pub = self.create_publisher(JointState, JOINT_STATES, SENSOR_QOS)
        self._diag_pub = self.create_publisher(DiagnosticArray, DIAGNOSTICS, RELIABLE_QOS)
        self.create_subscription(TwistStamped, CMD_VEL, self._on_cmd_vel, LATEST_COMMAND_QOS)
        self.create_subscription(Float64, GRIPPER_CMD, self._on_gripper_cmd, LATEST_COMMAND_QOS)
        self.create_timer(0.5, self.publish_diagnostics)
        self._threads = [threading.Thread(target=self._run_arm, name="arm", daemon=True),
                         threading.Thread(target=self.mocap.run, args=(self.stop,),
                                          name="mocap", daemon=True)]
        if cal.gripper.enabled:
            self._threads.append(threading.Thread(target=self.gripper.run, args=(self.stop,),
                                                  name="gripper", daemon=True))
        else:
            self.health["gripper"].set(OK, "disabled in the calibration")
        for thread in self._threads:
            thread.start()
        self.get_logger().info(
            f"robot {p.robot_ip}, Motive {p.mocap_server}, calibration {p.calibration_file}, "
            f"scene {p.scene.name!r}: waiting for {[o.name for o in p.scene.objects]}")

    # --- commands (executor thread) ------------------------------------------------------
    def _on_cmd_vel(self, msg: TwistStamped) -> None:
        t = msg.twist
        twist = (t.linear.x, t.linear.y, t.angular.z)
        late = stamp_problem(msg.header.stamp, time.time())
        if (msg.header.frame_id not in ("", FRAME) or not all(map(math.isfinite, twist))
                or late is not None):
            self.arm.shaper.counters.rejected += 1
            self.get_logger().warning(f"ignored cmd_vel {twist} in frame "
                                      f"{msg.header.frame_id!r}{', ' + late if late else ''} "
                                      "(taken as zero)", throttle_duration_sec=_WARN_PERIOD_S)
            twist = ZERO
        self.twist.set(twist)

    def _on_gripper_cmd(self, msg: Float64) -> None:
        if not math.isfinite(msg.data):
            self.arm.shaper.counters.rejected += 1
            self.get_logger().warning(f"ignored gripper_cmd {msg.data} (taken as zero)",
                                      throttle_duration_sec=_WARN_PERIOD_S)
        self.gripper.command(msg.data if math.isfinite(msg.data) else 0.0)

    # --- outputs (loop threads) ----------------------------------------------------------
    def _on_tool(self, tool: ToolState, stamp_s: float) -> None:
        stamp = _stamp(stamp_s)
        self._tool_pub.publish(planar_pose_msg(tool.x, tool.y, tool.yaw, tool.z, stamp))
        with self._lock:
            finger, finger_v = self._finger_state
        self._joint_pub.publish(joint_state_msg([tool.x, tool.y, tool.yaw, finger],
                                                [*tool.velocity, finger_v], stamp))

    def _on_fingers(self, opening: float, velocity: float) -> None:
        with self._lock:
            self._finger_state = (opening, velocity)

    def _on_body(self, body: BodyPose) -> None:
        with self._lock:
            pub = self._body_pubs.get(body.name)
            if pub is None:
                pub = self.create_publisher(PoseStamped, body_topic(body.name), SENSOR_QOS)
                self._body_pubs[body.name] = pub
        msg = PoseStamped()
        msg.header.frame_id = FRAME
        msg.header.stamp = _stamp(body.stamp)
        p, q = msg.pose.position, msg.pose.orientation
        p.x, p.y, p.z = body.position
        q.x, q.y, q.z, q.w = body.quat
        pub.publish(msg)  # type: ignore[attr-defined]

    def publish_diagnostics(self) -> None:
        """/ur5/diagnostics: one status per part."""
        msg = DiagnosticArray()
        msg.header.stamp = self.get_clock().now().to_msg()
        with self._lock:
            seen = set(self._body_pubs)
        missing = sorted({o.name for o in self.params.scene.objects} - seen)
        for key, health in self.health.items():
            level, message, values = health.snapshot()
            if key == "mocap" and missing and level == OK:
                message = f"streaming; not seen yet: {', '.join(missing)}"
            status = DiagnosticStatus(name=f"{NODE_NAME}/{key}", hardware_id=key,
                                      level=bytes([level]), message=message)
            status.values = [KeyValue(key=k, value=v) for k, v in sorted(values.items())]
            msg.status.append(status)
        self._diag_pub.publish(msg)

    # --- lifecycle -----------------------------------------------------------------------
    def _run_arm(self) -> None:
        self.arm.run(self.stop)
        if self.arm.fault:
            self.get_logger().fatal(f"arm fault, stopping the run: {self.arm.fault}")
            self.publish_diagnostics()
            self.stop.set()

    def shutdown(self) -> None:
        """Stop every loop (the arm loop stops the tool and closes its connection)."""
        self.stop.set()
        for thread in self._threads:
            thread.join(timeout=8.0)
        if self.health["arm"].level != ERROR:
            self.health["arm"].set(OK, "stopped")
        self.publish_diagnostics()
        c = self.arm.shaper.counters
        rclpy.logging.get_logger(f"{NODE_NAME}.exit").info(
            f"stopped: {c.clamped} commands clamped, {c.rejected} ignored, {c.accel_limited} "
            f"cycles acceleration-limited, {self.gripper.clamped} gripper commands clamped, "
            f"{self.arm.reconnects} robot reconnections")

    def exit_code(self) -> int:
        """1 after an arm fault (the run must stop), else 0."""
        return 1 if self.arm.fault else 0


def main(args: list[str] | None = None) -> int:
    """Run until SIGINT/SIGTERM (exit 0) or an arm fault (exit 1); bad parameters,
    calibration or ROS arguments exit 2 with one line on stderr."""
    return run_node("tamp-ur5-driver", DriverNode, args)


if __name__ == "__main__":
    sys.exit(main())
