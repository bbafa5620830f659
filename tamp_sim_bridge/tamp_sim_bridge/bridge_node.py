"""ROS 2 node `tamp_sim_bridge`: the stochastic MuJoCo execution world behind the topics
of OptiTrack and the UR5 (docs/ros.md's topic table), so that the planner cannot tell it
from the real cell.

Threads: the executor (main thread) runs the command callbacks, which only clamp and
latch; a physics thread steps the world one physics step at a time, paced against wall
time x real_time_factor from a single anchor, and publishes poses on a fixed grid of sim
time. Object poses can be noisy and late (pose_noise_std, pose_latency_s); robot poses
are exact. Stamps are wall time at real_time_factor 1, else sim time, and /clock is
published. Run: `tamp-sim-bridge --ros-args -p scene_file:=scene.yaml [-p name:=value]`;
see params.py for every parameter.
"""

from __future__ import annotations

import math
import sys
import threading

import rclpy
from geometry_msgs.msg import PoseStamped, TwistStamped
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.time import Time
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from tamp_planner.ros.interface import (
    CLOCK,
    CLOCK_QOS,
    CMD_VEL,
    FRAME,
    GRIPPER_CMD,
    JOINT_STATES,
    LATEST_COMMAND_QOS,
    SENSOR_QOS,
    STAMP_TOLERANCE_S,
    TOOL_POSE,
    body_topic,
    joint_state_msg,
    planar_pose_msg,
    stamp_problem,
)
from tamp_planner.ros.priority import raise_priority
from tamp_planner.ros.runner import given_params, init_node, run_node

from .params import NODE_NAME, BridgeParams, ParamError, parse_params
from .sim import (
    CommandLatch,
    DelayLine,
    ExecutionWorld,
    Limits,
    Pacer,
    Snapshot,
    Ticker,
    add_pose_noise,
    clamp_finger,
    clamp_twist,
)

RESET_TIMEOUT_S = 5.0  #: a reset (new scene_file or seed) waits this long for the physics
_WARN_PERIOD_S = 1.0


class SimBridge(Node):
    """The execution world as a node; raises ParamError before it builds anything."""

    def __init__(self, stop: threading.Event) -> None:
        init_node(self, NODE_NAME)
        self.params: BridgeParams = parse_params(given_params(self))
        p = self.params
        self.limits = Limits(p.max_linear_speed, p.max_yaw_rate, p.max_finger_speed)
        self._pose_pubs: dict[str, object] = {}
        self._build(p)
        self.clamped = 0  #: commands clamped to the limits
        self.rejected = 0  #: commands ignored (NaN/inf, wrong frame or stamp)
        self.fastest = (0.0, 0.0)  #: the fastest command applied: m/s, rad/s
        self.error: BaseException | None = None  #: what stopped the physics thread, if anything
        self._wall = Clock(clock_type=ClockType.SYSTEM_TIME)
        self._tool_pub = self.create_publisher(PoseStamped, TOOL_POSE, SENSOR_QOS)
        self._joint_pub = self.create_publisher(JointState, JOINT_STATES, SENSOR_QOS)
        self._clock_pub = (self.create_publisher(ClockMsg, CLOCK, CLOCK_QOS)
                           if p.sim_time else None)
        for name in ("scene_file", "seed"):  # the episode's: settable at run time (reset)
            if not self.has_parameter(name):
                self.declare_parameter(name, getattr(p, name))
        self._reset: tuple[BridgeParams, threading.Event] | None = None
        self._reset_lock = threading.Lock()
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.create_subscription(TwistStamped, CMD_VEL, self._on_cmd_vel, LATEST_COMMAND_QOS)
        self.create_subscription(Float64, GRIPPER_CMD, self._on_gripper_cmd, LATEST_COMMAND_QOS)
        self._stop = stop
        self._thread = threading.Thread(target=self._physics, name="physics", daemon=True)
        self._thread.start()
        if p.pose_rate_hz * self.sim.h > 1.0:
            self.get_logger().warning(
                f"pose_rate_hz {p.pose_rate_hz} exceeds the physics rate; poses are published "
                f"at most once per physics step ({1.0 / self.sim.h:.0f} Hz of sim time)")

    def _build(self, p: BridgeParams) -> None:
        """The episode's execution world, pacing and pose publishers for params p."""
        self.params = p
        self.sim = ExecutionWorld(p.scene, p.uncertainty, p.seed, p.workspace_margin,
                                  p.physics_config, p.reality)
        cell = self.sim.cell
        # the latch runs on wall time; the cell's latency is in sim time
        self.latch = CommandLatch(p.watchdog_s,
                                  latency_s=cell.command_latency_s / p.real_time_factor)
        self._noise = ((p.pose_noise_std, p.pose_noise_std) if p.pose_noise_std
                       else (cell.mocap_noise_m, cell.mocap_noise_rad))
        self.pacer = Pacer(p.real_time_factor, self.sim.h)
        self.ticker = Ticker(1.0 / p.pose_rate_hz, self.sim.time)
        self.delay = DelayLine(p.pose_latency_s or cell.mocap_latency_s)
        for name in self.sim.world.object_names:
            if name not in self._pose_pubs:
                self._pose_pubs[name] = self.create_publisher(PoseStamped, body_topic(name),
                                                              SENSOR_QOS)
        self._object_pubs = [self._pose_pubs[n] for n in self.sim.world.object_names]
        self.get_logger().info(
            f"scene {p.scene.name!r} ({len(p.scene.objects)} objects), b={self.sim.b}, "
            f"reality {p.reality.name} {cell.draws or ''}, "
            f"seed {p.seed}, real_time_factor {p.real_time_factor}, poses at "
            f"{p.pose_rate_hz} Hz")

    # --- reset between episodes (executor thread, applied by the physics thread) ---------
    def _on_set_parameters(self, params: list) -> SetParametersResult:
        """A new episode: scene_file and/or seed set at run time. The parameters are
        validated here; the physics thread builds the new world between two steps, and
        the call returns once it runs (or with the reason it was refused)."""
        given = {q.name: q.value for q in params}
        fixed = sorted(set(given) - {"scene_file", "seed", "use_sim_time"})
        if fixed:
            return SetParametersResult(successful=False,
                                       reason=f"{', '.join(fixed)}: set at start only")
        if not {"scene_file", "seed"} & set(given):
            return SetParametersResult(successful=True)
        try:
            p = parse_params({**given_params(self), **given})
        except ParamError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        done = threading.Event()
        with self._reset_lock:
            self._reset = (p, done)
        if not done.wait(RESET_TIMEOUT_S):
            with self._reset_lock:  # withdrawn: it must not land later, unannounced
                withdrawn = self._reset is not None and self._reset[1] is done
                if withdrawn:
                    self._reset = None
            if withdrawn or not done.wait(RESET_TIMEOUT_S):  # else it is being built
                return SetParametersResult(successful=False,
                                           reason="the physics thread is stuck")
        return SetParametersResult(successful=True)

    def _apply_reset(self) -> None:
        """Physics thread: swap in a pending episode's world."""
        with self._reset_lock:
            pending, self._reset = self._reset, None
        if pending is None:
            return
        self.sim.zero()
        self._build(pending[0])
        self.pacer.start(self.sim.time)
        pending[1].set()

    # --- commands (executor thread) ------------------------------------------------------
    def _on_cmd_vel(self, msg: TwistStamped) -> None:
        t = msg.twist
        twist = (t.linear.x, t.linear.y, t.angular.z)
        # the tolerance is wall time: off real time, the sender's /clock may lag as many
        # seconds of sim time as R times its wall-clock lag (a busy executor)
        late = stamp_problem(msg.header.stamp, self._clock_s(),
                             STAMP_TOLERANCE_S * max(1.0, self.params.real_time_factor))
        if msg.header.frame_id not in ("", FRAME):
            self._reject(f"cmd_vel in frame {msg.header.frame_id!r}, expected {FRAME!r}")
            twist = (0.0, 0.0, 0.0)
        elif late is not None:
            self._reject(f"cmd_vel {late}")
            twist = (0.0, 0.0, 0.0)
        elif not all(math.isfinite(v) for v in twist):
            self._reject(f"non-finite cmd_vel {twist}")
            twist = (0.0, 0.0, 0.0)
        else:
            twist, clamped = clamp_twist(*twist, self.limits)
            self.clamped += clamped
        self.fastest = (max(self.fastest[0], math.hypot(twist[0], twist[1])),
                        max(self.fastest[1], abs(twist[2])))
        self.latch.set_twist(twist)

    def _on_gripper_cmd(self, msg: Float64) -> None:
        rate = msg.data
        if not math.isfinite(rate):
            self._reject(f"non-finite gripper_cmd {rate}")
            rate = 0.0
        else:
            rate, clamped = clamp_finger(rate, self.limits)
            self.clamped += clamped
        self.latch.set_finger(rate)

    def _clock_s(self) -> float:
        """Now on the clock the bridge stamps with (s): sim time off real time, else wall."""
        if self.params.sim_time:
            return self.sim.time
        return self._wall.now().nanoseconds * 1e-9

    def _reject(self, what: str) -> None:
        self.rejected += 1
        self.get_logger().warning(f"ignored {what} (taken as zero)",
                                  throttle_duration_sec=_WARN_PERIOD_S)

    # --- physics (its own thread) ----------------------------------------------------------
    def _physics(self) -> None:
        """Step in real time x real_time_factor until stopped; publish on the tick grid. At
        raised priority where the system allows: it stands in for the robot, whose stop
        must not wait for a busy machine."""
        raise_priority()
        try:
            self.pacer.start(self.sim.time)
            while not self._stop.is_set():
                self._apply_reset()
                dropped = self.pacer.dropped_s
                for _ in range(self.pacer.steps_due(self.sim.time)):
                    self.sim.step(self.latch.command())
                    self._publish_due()
                if self.pacer.dropped_s > dropped:
                    self.get_logger().warning(
                        f"physics fell behind real time x {self.params.real_time_factor}: "
                        f"{self.pacer.dropped_s:.3f} s of sim time dropped so far",
                        throttle_duration_sec=_WARN_PERIOD_S)
                self._stop.wait(self.pacer.wait_s(self.sim.time))
        except Exception as exc:  # reported, then the node shuts down
            if self._stop.is_set() or not self.context.ok():
                return
            self.error = exc
            self.get_logger().fatal(f"physics thread stopped: {exc!r}")
            self._stop.set()
        finally:
            self.sim.zero()

    def _publish_due(self) -> None:
        t = self.sim.time
        if self.ticker.due(t):
            stamp = self._stamp(t)
            if self._clock_pub is not None:
                self._clock_pub.publish(ClockMsg(clock=stamp))
            snap = self.sim.snapshot()
            self._publish_robot(snap, stamp)
            noisy = add_pose_noise(snap, self._noise[0], self.sim.pose_rng, self._noise[1])
            self.delay.push(t, (noisy, stamp))
        for snap, stamp in self.delay.pop_ready(t):
            self._publish_objects(snap, stamp)

    def _stamp(self, sim_t: float):
        """Stamp of a capture at sim time sim_t (s): sim time off real time; in real time,
        the wall time at which that step was due (`Pacer.due_ago_s`), not the publish: the
        physics catches up in bursts of steps, and a recording read on publish times
        replays a smooth motion as bursts (docs/calibration.md)."""
        if self.params.sim_time:
            return Time(nanoseconds=round(sim_t * 1e9)).to_msg()
        ago_ns = round(self.pacer.due_ago_s(sim_t) * 1e9)
        return Time(nanoseconds=self._wall.now().nanoseconds - ago_ns).to_msg()

    def _publish_robot(self, snap: Snapshot, stamp) -> None:
        x, y, yaw, _ = snap.gripper
        self._tool_pub.publish(planar_pose_msg(x, y, yaw, self.sim.gripper_z, stamp))
        self._joint_pub.publish(joint_state_msg(snap.gripper, snap.gripper_vel, stamp))

    def _publish_objects(self, snap: Snapshot, stamp) -> None:
        for pub, (x, y, yaw), z in zip(self._object_pubs, snap.objects, snap.object_z,
                                       strict=True):
            pub.publish(planar_pose_msg(x, y, yaw, z, stamp))

    # --- shutdown --------------------------------------------------------------------------
    def shutdown(self) -> None:
        """Zero the command, stop the physics thread and log the command statistics."""
        self.latch.stop()
        self._stop.set()
        self._thread.join(timeout=2.0)
        self.sim.zero()
        rclpy.logging.get_logger(f"{NODE_NAME}.exit").info(
            f"stopped at sim time {self.sim.time:.2f} s: {self.clamped} commands clamped, "
            f"{self.rejected} ignored, fastest applied {self.fastest[0]:.4f} m/s "
            f"{self.fastest[1]:.4f} rad/s, {self.sim.workspace_stops} steps at the workspace "
            f"limit, {self.pacer.dropped_s:.3f} s of sim time dropped (late)")

    def exit_code(self) -> int:
        """1 if the physics thread failed, else 0."""
        return 1 if self.error is not None else 0


def main(args: list[str] | None = None) -> int:
    """Run the bridge until SIGINT/SIGTERM (exit 0); bad parameters or ROS arguments exit 2
    with one line on stderr, a failure of the physics thread exits 1."""
    return run_node("tamp-sim-bridge", SimBridge, args)


if __name__ == "__main__":
    sys.exit(main())
