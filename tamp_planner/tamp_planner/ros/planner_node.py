"""`tamp-planner-node`: TAMPC / UAMPC / MPC over ROS 2.

Subscribes to /optitrack/<body>/pose for every object of the scene and to /ur5/tool_pose
(and /ur5/joint_states for the fingers); once the objects are at rest it syncs its MuJoCo
planning world from them, decides, streams the chosen velocity on /tamp/cmd_vel for dt,
then zero, waits t_rest and repeats until success, failure or the time limit. It
publishes /tamp/plan (MarkerArray) and /tamp/status (DiagnosticArray).

Threads: the episode loop (planning included) runs in a thread of its own; a single
executor thread serves the pose callbacks and the 50 Hz command stream meanwhile.

Safety: the command stream is zero whenever motion capture is stale (> 0.2 s), not
finite or missing a body; the status says why, and the node keeps running.

Parameters: scene_file (required), task, planner, uncertainty, seed, time_limit_s,
command_rate_hz, and every planner setting of tamp_planner.config by name (dt, n_max,
weights.w_edge, physics.timestep, ...). Unknown or invalid values stop the node at start
with exit status 2 and a one-line reason.
"""

from __future__ import annotations

import dataclasses
import signal
import sys
import threading
import time

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, TwistStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from visualization_msgs.msg import MarkerArray

from . import ros_io
from .config import (
    TIME_LIMIT_S,
    PlannerConfig,
    config_from_overrides,
    parse_uncertainty,
    task_config,
)
from .episode import dropped_objects, grasp_verdict, ready
from .grasp import close_action, close_duration
from .observer import Observer, Sample
from .planners import PLANNERS, Decision, make_planner
from .ros_markers import plan_markers, status_msg
from .scene import Scene, SceneError, load_scene
from .world import World

TOOL = "tool"  #: observer name of the gripper pose


class ParameterError(ValueError):
    """A node parameter is unknown or invalid."""


#: Settings whose None has no ROS parameter value; 0 stands for it (every core, every object).
_NONE_AS_ZERO = {"nthread": 0, "physics.noise_reach": 0.0}


def _config_defaults(cfg: PlannerConfig | None = None) -> dict[str, object]:
    """Flat name -> value of every planner setting of cfg (default: the push defaults;
    None as 0, see _NONE_AS_ZERO)."""
    cfg = cfg or PlannerConfig()
    out: dict[str, object] = {}
    for prefix, obj in (("", cfg), ("weights.", cfg.weights), ("physics.", cfg.physics)):
        for f in dataclasses.fields(obj):
            if f.name in ("weights", "physics"):
                continue
            value = getattr(obj, f.name)
            name = prefix + f.name
            out[name] = _NONE_AS_ZERO[name] if value is None else value
    return out


def config_from_values(values: dict[str, object]) -> PlannerConfig:
    """The PlannerConfig of flat parameter values (every setting by name, 0 for None as in
    _NONE_AS_ZERO). Raises ValueError for an invalid value."""
    overrides = {k: values[k] for k in _config_defaults()}
    for name in _NONE_AS_ZERO:
        overrides[name] = overrides[name] or None
    return config_from_overrides(overrides)


NODE_DEFAULTS: dict[str, object] = {
    "scene_file": "", "task": "push", "planner": "tampc", "uncertainty": "medium", "seed": 0,
    "time_limit_s": TIME_LIMIT_S, "command_rate_hz": 50.0,
}


def _coerce(name: str, value: object, default: object) -> object:
    """A parameter value in the type of its default (ints are accepted for floats; a number
    for `uncertainty`); raise ParameterError naming the parameter otherwise."""
    if name == "uncertainty" and isinstance(value, (int, float)) and not isinstance(value, bool):
        return value
    if isinstance(default, bool) or isinstance(default, str):
        ok = type(value) is type(default)
    elif isinstance(default, int):
        ok = isinstance(value, int) and not isinstance(value, bool)
    else:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        value = float(value) if ok else value
    if not ok:
        raise ParameterError(f"parameter {name!r} must be a {type(default).__name__}, "
                             f"got {value!r}")
    return value


def _decision_summary(decisions: list[float]) -> dict[str, object]:
    """Status fields of the decisions so far: count, total and each time (s)."""
    return {"n_actions": len(decisions), "planning_time_s": float(sum(decisions)),
            "decision_times_s": ",".join(f"{d:.4f}" for d in decisions)}


class PlannerNode(Node):
    """Thin ROS shell around a planner, an observer and the episode loop."""

    def __init__(self) -> None:
        super().__init__("tamp_planner")
        self._settings = self._read_parameters()
        self.scene: Scene = self._settings["scene"]
        self.cfg: PlannerConfig = self._settings["cfg"]
        self.world = World(self.scene, self.cfg.physics)
        rng = np.random.default_rng(self._settings["seed"])
        self.planner = make_planner(self._settings["planner"], self.world, self.cfg,
                                    self._settings["b"], rng)
        self.observer = Observer([o.name for o in self.scene.objects] + [TOOL])
        self._finger = self.scene.gripper.opening
        self._cmd = np.zeros(4)
        self._cmd_lock = threading.Lock()
        self._status = {"state": "waiting", "reason": "no motion capture yet"}
        self._stop = threading.Event()
        self._fault: str | None = "no motion capture yet"

        self.cmd_pub = self.create_publisher(TwistStamped, ros_io.CMD_VEL,
                                             ros_io.COMMAND_QOS)
        self.grip_pub = self.create_publisher(Float64, ros_io.GRIPPER_CMD, ros_io.COMMAND_QOS)
        self.plan_pub = self.create_publisher(MarkerArray, ros_io.PLAN, ros_io.LATCHED_QOS)
        self.status_pub = self.create_publisher(DiagnosticArray, ros_io.STATUS,
                                                ros_io.LATCHED_QOS)
        for obj in self.scene.objects:
            self.create_subscription(PoseStamped, ros_io.body_topic(obj.name),
                                     lambda m, n=obj.name: self._on_pose(n, m),
                                     ros_io.SENSOR_QOS)
        self.create_subscription(PoseStamped, ros_io.TOOL_POSE,
                                 lambda m: self._on_pose(TOOL, m), ros_io.SENSOR_QOS)
        self.create_subscription(JointState, ros_io.JOINT_STATES, self._on_joints,
                                 ros_io.SENSOR_QOS)
        rate = self._settings["command_rate_hz"]
        self.create_timer(1.0 / rate, self._stream)
        self.create_timer(0.5, self._publish_status)
        self._loop = threading.Thread(target=self._run, daemon=True)
        self._loop.start()

    # --- parameters ------------------------------------------------------------------------
    def _read_parameters(self) -> dict:
        """Declare, read and validate every parameter; raise ParameterError on a bad one."""
        unknown = (set(self._parameter_overrides) - set(NODE_DEFAULTS)
                   - set(_config_defaults()) - {"use_sim_time"})
        if unknown:
            raise ParameterError(f"unknown parameter {sorted(unknown)[0]!r}")
        scene_file = self._declare("scene_file", "")
        if not scene_file:
            raise ParameterError("parameter 'scene_file' is required")
        try:
            scene = load_scene(scene_file)
        except (SceneError, OSError) as exc:
            raise ParameterError(f"parameter 'scene_file' {scene_file}: {exc}") from None
        # the planner settings default to the scene task's (tamp_planner.config.TASK_DEFAULTS)
        defaults = {**NODE_DEFAULTS, **_config_defaults(task_config(scene.task))}
        values = {name: self._declare(name, default) for name, default in defaults.items()}
        if values["planner"] not in PLANNERS:
            raise ParameterError(f"parameter 'planner' must be one of {', '.join(PLANNERS)}, "
                                 f"got {values['planner']!r}")
        try:
            cfg = config_from_values(values)
            b = parse_uncertainty(values["uncertainty"])
        except (ValueError, TypeError) as exc:
            raise ParameterError(str(exc)) from None
        for name in ("time_limit_s", "command_rate_hz"):
            if not values[name] > 0:
                raise ParameterError(f"parameter {name!r} must be > 0, got {values[name]}")
        if values["command_rate_hz"] < 50.0:
            raise ParameterError("parameter 'command_rate_hz' must be >= 50")
        return {**values, "scene": scene, "cfg": cfg, "b": b}

    def _declare(self, name: str, default: object) -> object:
        """Declare a parameter (once) and return its value in the type of its default."""
        if not self.has_parameter(name):
            self.declare_parameter(name, default, ParameterDescriptor(dynamic_typing=True))
        return _coerce(name, self.get_parameter(name).value, default)

    # --- inputs ----------------------------------------------------------------------------
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_pose(self, body: str, msg: PoseStamped) -> None:
        x, y, yaw = ros_io.pose_msg_to_planar(msg)
        self.observer.update(body, Sample(self._now(), x, y, float(msg.pose.position.z), yaw))

    def _on_joints(self, msg: JointState) -> None:
        if "fingers" in msg.name:
            value = msg.position[list(msg.name).index("fingers")]
            if np.isfinite(value):
                self._finger = float(value)

    # --- outputs ---------------------------------------------------------------------------
    def _set_command(self, u: np.ndarray) -> None:
        with self._cmd_lock:
            self._cmd = np.array(u, dtype=float)

    def _stream(self) -> None:
        """Publish the current command; zero whenever motion capture is not trustworthy."""
        self._fault = self.observer.problem(self._now())
        with self._cmd_lock:
            u = np.zeros(4) if self._fault else self._cmd.copy()
        stamp = self.get_clock().now().to_msg()
        self.cmd_pub.publish(ros_io.twist_msg(u[0], u[1], u[2], stamp))
        self.grip_pub.publish(Float64(data=float(u[3])))

    def _set_status(self, **fields: object) -> None:
        self._status = {**self._status, **fields}
        self._publish_status()

    def _publish_status(self) -> None:
        status = dict(self._status)
        if self._fault and status["state"] == "running":
            status["reason"] = self._fault
        self.status_pub.publish(status_msg(status, self.get_clock().now().to_msg()))

    # --- the episode -----------------------------------------------------------------------
    def _sleep(self, seconds: float) -> None:
        """Sleep on the node clock (sim time aware), in small wall-clock slices."""
        end = self._now() + seconds
        while not self._stop.is_set() and self._now() < end:
            time.sleep(0.002)

    def _wait_ready(self) -> None:
        """Block until every body is observed, healthy and at rest."""
        while not self._stop.is_set():
            problem = self.observer.problem(self._now())
            if problem is None and self.observer.at_rest(self._now()):
                return
            if problem is not None and self._status.get("reason") != problem:
                self._set_status(reason=problem)
            time.sleep(0.005)

    def _observed_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Planning-world state synced from the latest poses, and the objects' heights (m)."""
        names = [o.name for o in self.scene.objects]
        objects = np.array([self.observer.planar(n) for n in names])
        gx, gy, gyaw = self.observer.planar(TOOL)
        state = self.world.with_poses(self.world.get_state(), objects=objects,
                                      gripper=[gx, gy, gyaw, self._finger])
        heights = np.array([self.observer.latest(n).z for n in names])
        return state, heights

    def _dropped(self, state: np.ndarray, heights: np.ndarray) -> bool:
        """An object's observed centre is off the table top, or it fell."""
        return bool(dropped_objects(self.world, state, heights))

    def _judge(self, state: np.ndarray, heights: np.ndarray) -> str | None:
        """'success', 'dropped', 'grasp_missed' or None (carry on). A clutter target resting
        in the hand is grasped first, and judged by the fingers' opening."""
        if self._dropped(state, heights):
            return "dropped"
        if not ready(self.world, state):
            return None
        if self.scene.task == "clutter":
            state, heights = self._grasp()
            if self._dropped(state, heights):
                return "dropped"
        return grasp_verdict(self.world, state)

    def _grasp(self) -> tuple[np.ndarray, np.ndarray]:
        """Close the fingers (arm still), wait for rest, and observe again."""
        speed = self.cfg.max_finger_speed
        self._set_status(reason="grasping")
        self._set_command(close_action(speed))
        self._sleep(close_duration(self.world, speed))
        self._set_command(np.zeros(4))
        self._wait_ready()
        return self._observed_state()

    def _execute(self, decision: Decision) -> None:
        """Stream the action for dt (node clock), then zero; abort on a motion-capture fault.

        Planning can starve the pose callbacks on a loaded machine while the robot stands
        still, so the stream starts only once the poses are fresh again (up to 1 s)."""
        fresh_by = self._now() + 1.0
        while self.observer.problem(self._now()) and self._now() < fresh_by:
            time.sleep(0.002)
        self._fault = self.observer.problem(self._now())
        if self._fault:
            self.get_logger().warning(f"action skipped: {self._fault}")
            return
        self._set_command(decision.action)
        end = self._now() + self.cfg.dt
        while not self._stop.is_set() and self._now() < end:
            problem = self.observer.problem(self._now())
            if problem:
                self.get_logger().warning(f"action aborted: {problem}")
                break
            time.sleep(0.002)
        self._set_command(np.zeros(4))

    def _run(self) -> None:
        """The whole episode (runs once, in its own thread)."""
        decisions: list[float] = []  # decision times (s)
        self._wait_ready()
        if self._stop.is_set():
            return
        start = self._now()
        self._set_status(state="running", reason="")
        while not self._stop.is_set():
            self._wait_ready()
            if self._stop.is_set():
                return
            state, heights = self._observed_state()
            outcome = self._judge(state, heights)
            elapsed = self._now() - start
            if outcome is None and elapsed >= self._settings["time_limit_s"]:
                outcome = "timeout"
            if outcome is not None:
                self._finish(outcome, decisions, elapsed)
                return
            decision = self.planner.decide(state)
            decisions.append(decision.decision_time_s)
            self.plan_pub.publish(plan_markers(self.world, state, decision, self.cfg,
                                               self.get_clock().now().to_msg()))
            self._set_status(chosen_speed=decision.speed,
                             decision_time_s=decision.decision_time_s,
                             elapsed_s=self._now() - start,
                             **_decision_summary(decisions))
            self._execute(decision)
            self._sleep(self.cfg.t_rest)

    def _finish(self, outcome: str, decisions: list[float], elapsed: float) -> None:
        self._set_command(np.zeros(4))
        state = "success" if outcome == "success" else "failed"
        self._set_status(state=state, reason="" if state == "success" else outcome,
                         elapsed_s=elapsed, **_decision_summary(decisions))
        self.get_logger().info(f"episode {state} after {len(decisions)} actions, "
                               f"{elapsed:.2f} s")

    def shutdown(self) -> None:
        """Stop the loop (waiting for a decision in progress) and send a final zero command."""
        self._stop.set()
        self._set_command(np.zeros(4))
        self._loop.join(timeout=30.0)
        stamp = self.get_clock().now().to_msg()
        self.cmd_pub.publish(ros_io.twist_msg(0.0, 0.0, 0.0, stamp))
        self.planner.close()


def main(argv: list[str] | None = None) -> int:
    """Entry point of `tamp-planner-node`. SIGINT/SIGTERM stop it after a zero command."""
    rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    try:
        node = PlannerNode()
    except ParameterError as exc:
        print(f"tamp-planner-node: error: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    ros_io.spin_until(node, stop, node.shutdown)
    return 0


if __name__ == "__main__":
    sys.exit(main())
