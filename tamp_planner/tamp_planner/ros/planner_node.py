"""`tamp-planner-node`: TAMPC / UAMPC / MPC over ROS 2.

Subscribes to /optitrack/<body>/pose for every object of the scene and to /ur5/tool_pose
(and /ur5/joint_states for the fingers). It runs the episode loop of
`tamp_planner.episode` (the one `tamp episode` runs) with `TopicExecution` as its
execution side: once the objects are at rest it syncs its MuJoCo planning world from
them, decides, streams the chosen velocity on /tamp/cmd_vel for dt, then zero, waits
t_rest and repeats until success, failure or the time limit. It publishes /tamp/plan
(MarkerArray), /tamp/status (DiagnosticArray: at start, every 0.5 s and on each change)
and /tamp/scene (MarkerArray: the table, safe zone, goal, objects and gripper at their
latest poses, 10 Hz); the final status carries the episode's `EpisodeResult` as JSON
(value `result`).

Threads: the episode loop runs in a thread of its own, and the next decision is prepared
in another while an action runs (`tamp_planner.lookahead`), then repaired there from the
first poses at rest within t_rest (`lookahead_at_rest`); a single executor thread
serves the pose callbacks; the 50 Hz command stream has a thread of its own at raised
priority (50 Hz of sim time under use_sim_time, and never slower than 50 Hz of wall time).

Safety: the command stream is zero whenever motion capture is stale (> 0.2 s), not
finite or missing a body, or its last pose of a body was refused (`interface.pose_problem`:
another frame, a stamp > 1 s from the node's clock, off the cell, not a unit quaternion);
the status says why and counts the refused poses (`refused_poses`), and the node keeps
running.

Parameters (`planner_params.PlannerNodeParams`): scene_file (required), planner,
uncertainty, seed, time_limit_s, command_rate_hz, and every planner setting of
tamp_planner.config by name (dt, n_max, weights.w_edge, physics.timestep, ...), defaulting
to the scene task's; from `-p name:=value` or a params file (`--params-file`, an example in
the package's config/planner_node.params.yaml). Unknown or invalid values stop the node at
start with exit status 2 and a one-line reason.
"""

from __future__ import annotations

import json
import sys
import threading
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, TwistStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from visualization_msgs.msg import MarkerArray

from ..config import PlannerConfig
from ..episode import EpisodeResult, Interrupted, Names, Observation, Progress, run_loop
from ..observer import Observer, Sample
from ..planners import Decision
from ..remote import make_policy
from ..scene import Scene
from ..streams import episode_streams
from ..world import NU, World
from . import interface
from .execution import CUT_SHORT, TOOL, TopicExecution
from .markers import plan_markers, status_msg
from .planner_params import NODE_NAME, PlannerNodeParams, parse_params
from .priority import raise_priority, restore_priority
from .runner import given_params, init_node, run_node
from .scene_markers import scene_markers

#: how often (wall s) the stream looks at the node clock under use_sim_time: /clock comes
#: at the bridge's pose rate (120 Hz of sim time)
_SIM_POLL_S = 0.001


class PlannerNode(Node):
    """Thin ROS shell around a planner, an observer and the episode loop."""

    def __init__(self, stop: threading.Event) -> None:
        init_node(self, NODE_NAME)
        restore_priority()  # DDS threads are up raised; rollouts and the planning child not
        self.params: PlannerNodeParams = parse_params(given_params(self))
        p = self.params
        self.scene: Scene = p.scene
        self.cfg: PlannerConfig = p.config
        self.world = World(self.scene, self.cfg.physics)
        self.planner = make_policy(p.planner, self.world, self.cfg, p.uncertainty,
                                   episode_streams(p.seed).planner)
        self.observer = Observer([o.name for o in self.scene.objects] + [TOOL])
        self._finger = self.scene.gripper.opening
        self._cmd = np.zeros(NU)
        self._cmd_lock = threading.Lock()
        self._wake = threading.Event()  #: the command changed: stream it now
        #: every status carries the node's action duration and command rate, so that a
        #: reader of the run (bringup's recording check) need not resolve its settings again
        self._status: dict[str, object] = {"state": "waiting", "reason": "no motion capture yet",
                                           "dt": self.cfg.dt,
                                           "command_rate_hz": p.command_rate_hz}
        self._stop = stop
        self._fault: str | None = "no motion capture yet"
        self.result: EpisodeResult | None = None
        self.error: str | None = None  #: what stopped the episode loop, if it failed

        self.cmd_pub = self.create_publisher(TwistStamped, interface.CMD_VEL,
                                             interface.COMMAND_QOS)
        self.grip_pub = self.create_publisher(Float64, interface.GRIPPER_CMD,
                                              interface.COMMAND_QOS)
        self.plan_pub = self.create_publisher(MarkerArray, interface.PLAN, interface.LATCHED_QOS)
        self.status_pub = self.create_publisher(DiagnosticArray, interface.STATUS,
                                                interface.LATCHED_QOS)
        self.scene_pub = self.create_publisher(MarkerArray, interface.SCENE,
                                               interface.LATCHED_QOS)
        self._scene_base = self.world.get_state()  # its own copy: the loop uses self.world
        for obj in self.scene.objects:
            self.create_subscription(PoseStamped, interface.body_topic(obj.name),
                                     lambda m, n=obj.name: self._on_pose(n, m),
                                     interface.SENSOR_QOS)
        self.create_subscription(PoseStamped, interface.TOOL_POSE,
                                 lambda m: self._on_pose(TOOL, m), interface.SENSOR_QOS)
        self.create_subscription(JointState, interface.JOINT_STATES, self._on_joints,
                                 interface.SENSOR_QOS)
        self._streamer = threading.Thread(target=self._stream_loop, name="command-stream",
                                          args=(1.0 / p.command_rate_hz,), daemon=True)
        self.create_timer(0.5, self._publish_status)
        self.create_timer(0.1, self._publish_scene)
        self._publish_scene()  # the scene at its start poses, before any pose is heard
        self._publish_status()  # 'waiting' from the start: a recording holds it in its first chunk
        self.execution = TopicExecution(
            self.world, self.cfg, self.observer, self._now, self._set_command,
            lambda: self._finger, lambda reason: self._set_status(reason=reason),
            lambda text: self.get_logger().warning(text), stop)
        self._loop = threading.Thread(target=self._run, name="episode", daemon=True)
        self._streamer.start()
        self._loop.start()

    # --- inputs ----------------------------------------------------------------------------
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_pose(self, body: str, msg: PoseStamped) -> None:
        now = self._now()
        why = interface.pose_problem(msg, now)
        if why is not None:  # zero commands until a good pose comes; the status says why
            self.observer.refuse(body, now, why)
            self.get_logger().warning(f"refused a pose of {body}: {why}",
                                      throttle_duration_sec=1.0)
            return
        x, y, yaw = interface.pose_msg_to_planar(msg)
        self.observer.update(body, Sample(now, x, y, float(msg.pose.position.z), yaw))

    def _on_joints(self, msg: JointState) -> None:
        if "fingers" in msg.name:
            value = msg.position[list(msg.name).index("fingers")]
            if np.isfinite(value):
                self._finger = float(value)

    # --- outputs ---------------------------------------------------------------------------
    def _set_command(self, u: np.ndarray) -> None:
        with self._cmd_lock:
            changed = not np.array_equal(self._cmd, u)
            self._cmd = np.array(u, dtype=float)
        if changed:
            self._wake.set()

    def _stream_loop(self, period_s: float) -> None:
        """Stream the command every period_s until the node stops, on a thread of its own
        at raised priority: a backlog of pose callbacks on the executor (a 10 kHz burst)
        or the planning beside it cannot thin the stream out, as they did a timer on the
        executor. A new command goes out at once (`_set_command` wakes the loop), so an
        action starts and ends on the node clock, not up to a period late.

        The period runs on both clocks, whichever comes first: the wall clock (the
        execution side's watchdog is wall time), and the node clock, which is sim time
        under use_sim_time. So a bridge running R times faster than real time gets the
        same commands per second of its time as at real time (period_s / R of wall time
        apart), and an action of dt holds dt x rate commands whatever R. A late tick is not
        made up for with a burst."""
        raise_priority()
        sim_time = bool(self.get_parameter("use_sim_time").value)
        poll_s = _SIM_POLL_S if sim_time else period_s  # the node clock moves with /clock
        due_wall, due_node = time.monotonic(), self._now()
        while not self._stop.is_set():
            self._stream()
            due_wall, due_node = due_wall + period_s, due_node + period_s
            due_wall, due_node = max(due_wall, time.monotonic()), max(due_node, self._now())
            while not self._stop.is_set():
                left = due_wall - time.monotonic()
                if left <= 0.0 or (sim_time and self._now() >= due_node):
                    break
                if self._wake.wait(min(left, poll_s)):  # a new command: out at once
                    self._wake.clear()
                    due_wall, due_node = time.monotonic(), self._now()
                    break

    def _stream(self) -> None:
        """Publish the current command; zero whenever motion capture is not trustworthy."""
        self._fault = self.observer.problem(self._now())
        with self._cmd_lock:
            u = np.zeros(NU) if self._fault else self._cmd.copy()
        stamp = self.get_clock().now().to_msg()
        self.cmd_pub.publish(interface.twist_msg(u[0], u[1], u[2], stamp))
        self.grip_pub.publish(Float64(data=float(u[3])))

    def _set_status(self, **fields: object) -> None:
        self._status = {**self._status, **fields}
        self._publish_status()

    def _publish_status(self) -> None:
        status = {**self._status, "refused_poses": sum(self.observer.refused.values())}
        cut = str(status.get("reason", "")).startswith(CUT_SHORT)
        if self._fault and status["state"] == "running" and not cut:
            status["reason"] = self._fault  # (a cut-short action's reason already says it)
        self.status_pub.publish(status_msg(status, self.get_clock().now().to_msg()))

    def _publish_scene(self) -> None:
        """/tamp/scene at the latest poses of every body (the scene's start poses for a
        body not heard yet)."""
        state = self._scene_base
        if all(self.observer.latest(b) is not None for b in self.observer.bodies):
            objects = np.array([self.observer.planar(o.name) for o in self.scene.objects])
            gripper = [*self.observer.planar(TOOL), self._finger]
            if np.all(np.isfinite(objects)) and np.all(np.isfinite(gripper)):
                state = self.world.with_poses(self._scene_base, objects, gripper)
        self.scene_pub.publish(scene_markers(self.world, state,
                                             self.get_clock().now().to_msg()))

    def _on_decision(self, decision: Decision, obs: Observation, progress: Progress) -> None:
        self.plan_pub.publish(plan_markers(self.world, obs.state, decision, self.cfg,
                                           self.get_clock().now().to_msg()))
        info = decision.info  # the pipeline's figures (`tamp_planner.lookahead`)
        self._set_status(state="running", reason="", chosen_speed=decision.speed,
                         decision_time_s=decision.decision_time_s, wait_s=info["wait_s"],
                         repair=info["repair"], prediction_error_m=info["prediction_error_m"],
                         steps=info["steps"], n_actions=len(progress.decisions),
                         planning_time_s=progress.planning_s,
                         planning_compute_s=sum(progress.compute), elapsed_s=progress.total_s)

    # --- the episode -----------------------------------------------------------------------
    def _run(self) -> None:
        """The whole episode (runs once, in its own thread): `run_loop` over the topics.
        With the planner in a process of its own this thread's work is light, and it runs
        at the stream's raised priority: at normal priority, starved while it held the GIL,
        it held the stream back with it (`priority`, "One niceness per GIL")."""
        if self.cfg.planner_process:
            raise_priority()  # the threads it starts (the lookahead's) inherit it
        p = self.params
        names = Names.of(self.scene, p.planner, p.uncertainty, p.seed)
        if p.await_recorder:
            self.execution.before_begin = lambda: self._await_recorder(p.await_recorder,
                                                                       p.await_recorder_s)
        try:
            result = run_loop(self.world, self.planner, self.execution, self.cfg, names,
                              p.time_limit_s, on_decision=self._on_decision)
        except Interrupted:
            return
        except Exception as exc:  # reported: a failed status, exit 1
            self.error = f"planner error: {type(exc).__name__}: {exc}"
            self.get_logger().fatal(self.error)
            self._set_command(np.zeros(NU))
            self._set_status(state="failed", reason=self.error)
            self._stop.set()
            return
        self.result = result
        self._set_command(np.zeros(NU))
        state = "success" if result.success else "failed"
        self._set_status(state=state, reason=result.failure or "",
                         n_actions=result.n_actions, planning_time_s=result.planning_time_s,
                         elapsed_s=result.total_time_s, result=json.dumps(result.to_dict()))
        self.get_logger().info(f"episode {state} after {result.n_actions} actions, "
                               f"{result.total_time_s:.2f} s")

    def _await_recorder(self, node_name: str, timeout_s: float) -> None:
        """Wait until the node `node_name` subscribes to each of the planner's publishers and
        every subscription seen is matched (wall clock, at most timeout_s), so that a
        recording holds the planner's side from its first message; then warn and go on."""
        pubs = {interface.CMD_VEL: self.cmd_pub, interface.GRIPPER_CMD: self.grip_pub,
                interface.PLAN: self.plan_pub, interface.STATUS: self.status_pub}
        deadline = time.monotonic() + timeout_s
        while True:
            missing = [topic for topic, pub in pubs.items() if not self._matched(
                topic, pub, node_name)]
            if not missing:
                return
            if self._stop.is_set():
                raise Interrupted("the node is shutting down")
            if time.monotonic() > deadline:
                self.get_logger().warning(f"{node_name} does not hear {', '.join(missing)} "
                                          f"after {timeout_s:.0f} s; going on")
                return
            time.sleep(0.01)

    def _matched(self, topic: str, pub, node_name: str) -> bool:
        infos = self.get_subscriptions_info_by_topic(topic)
        return (any(i.node_name == node_name for i in infos)
                and pub.get_subscription_count() >= len(infos))

    # --- lifecycle -------------------------------------------------------------------------
    def shutdown(self) -> None:
        """Stop the loop (waiting for a decision in progress) and send a final zero command."""
        self._stop.set()
        self._set_command(np.zeros(NU))
        self._loop.join(timeout=30.0)
        self._streamer.join(timeout=2.0)
        stamp = self.get_clock().now().to_msg()
        self.cmd_pub.publish(interface.twist_msg(0.0, 0.0, 0.0, stamp))
        self.grip_pub.publish(Float64(data=0.0))
        self.planner.close()

    def exit_code(self) -> int:
        """1 if the episode loop failed with an error, else 0 (the episode's outcome is in
        the status)."""
        return 1 if self.error else 0


def main(args: list[str] | None = None) -> int:
    """Entry point of `tamp-planner-node`. SIGINT/SIGTERM stop it after a zero command."""
    return run_node("tamp-planner-node", PlannerNode, args)


if __name__ == "__main__":
    sys.exit(main())
