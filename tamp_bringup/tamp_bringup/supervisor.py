"""bringup's own node: it watches /tamp/status, streams zeros to stop the gripper, resets
the sim bridge between the episodes of a batch; and the wait for an episode's end."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any


@dataclass
class Watch:
    """What the bringup node has seen on /tamp/status."""

    state: str = "waiting"
    values: dict[str, str] = field(default_factory=dict)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def clear(self) -> None:
        """Forget the last episode's status."""
        with self.lock:
            self.state, self.values = "waiting", {}


class Spinner:
    """A node of its own rclpy context, spun by an executor on a thread of its own until
    close() (bringup's supervisor, the preflight's graph probe)."""

    def __init__(self, rclpy: Any, node: Any, context: Any) -> None:
        from rclpy.executors import SingleThreadedExecutor

        self._rclpy, self.node, self.context = rclpy, node, context
        self._executor = SingleThreadedExecutor(context=context)
        self._executor.add_node(node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        try:
            self._executor.spin()
        except Exception:  # the context shut down
            pass

    def close(self) -> None:
        """Stop spinning, shut the context down and destroy the node."""
        self._executor.shutdown(timeout_sec=1.0)
        self._rclpy.try_shutdown(context=self.context)  # wakes the spinning thread
        self._thread.join(timeout=5.0)  # before the interpreter exits (else std::terminate)
        self.node.destroy_node()


class Supervisor:
    """A small rclpy node: watches /tamp/status and can stop the gripper itself. With
    sim_time its clock is the bridge's /clock, so that its commands are stamped on the
    clock the bridge checks them against."""

    def __init__(self, domain: int, sim_time: bool = False) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.context import Context
        from rclpy.node import Node
        from rclpy.parameter import Parameter
        from rclpy.signals import SignalHandlerOptions
        from std_msgs.msg import Float64

        from tamp_planner.ros import interface
        from tamp_planner.topics import status_values

        self._rclpy, self._ros_io, self.watch = rclpy, interface, Watch()
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain,
                   signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node("tamp_bringup", context=self.context, enable_rosout=False,
                         parameter_overrides=[Parameter("use_sim_time", value=sim_time)])
        self.cmd_pub = self.node.create_publisher(interface.TwistStamped, interface.CMD_VEL,
                                                  interface.COMMAND_QOS)
        self._float = Float64
        self.grip_pub = self.node.create_publisher(Float64, interface.GRIPPER_CMD,
                                                   interface.COMMAND_QOS)

        def on_status(msg: Any) -> None:
            values = status_values(msg)
            with self.watch.lock:
                self.watch.state = values.get("state", self.watch.state)
                self.watch.values = values

        self.node.create_subscription(DiagnosticArray, interface.STATUS, on_status,
                                      interface.RELIABLE_QOS)
        self._spinner = Spinner(rclpy, self.node, self.context)

    def stop_gripper(self, seconds: float = 0.3) -> None:
        """Stream zero velocity for a moment (the execution node also stops on silence)."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            stamp = self.node.get_clock().now().to_msg()
            self.cmd_pub.publish(self._ros_io.twist_msg(0.0, 0.0, 0.0, stamp))
            self.grip_pub.publish(self._float(data=0.0))
            time.sleep(0.02)

    def reset_bridge(self, scene_file: str, seed: int, timeout_s: float = 15.0) -> str | None:
        """Set the sim bridge up for the next episode (its scene_file and seed parameters,
        through its parameter service); None, or why it did not take them."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        client = self.node.create_client(SetParameters, "/tamp_sim_bridge/set_parameters")
        try:
            if not client.wait_for_service(timeout_sec=timeout_s):
                return "the sim bridge's parameter service did not answer"
            request = SetParameters.Request(parameters=[
                Parameter("scene_file", value=scene_file).to_parameter_msg(),
                Parameter("seed", value=seed).to_parameter_msg()])
            future = client.call_async(request)
            deadline = time.monotonic() + timeout_s
            while not future.done():
                if time.monotonic() > deadline:
                    return f"the sim bridge did not reset within {timeout_s:.0f} s"
                time.sleep(0.01)
            refused = [r.reason for r in future.result().results if not r.successful]
            return f"the sim bridge refused the reset: {'; '.join(refused)}" if refused else None
        finally:
            self.node.destroy_client(client)

    def close(self) -> None:
        """Shut the node down."""
        self._spinner.close()



def supervise(procs: dict[str, Callable[[], str | None]], sup: Supervisor, timeout_s: float,
              interrupted: threading.Event) -> tuple[str, str | None]:
    """Wait for the end of the episode: ('success'|'failed', reason) or ('aborted', why)
    when a process of procs (name -> how it ended, or None while it runs; the recorder
    among them) dies, on an interrupt or timeout."""
    deadline = time.monotonic() + timeout_s
    while True:
        with sup.watch.lock:
            state, values = sup.watch.state, dict(sup.watch.values)
        if state in ("success", "failed"):
            return state, values.get("reason") or None
        if interrupted.is_set():  # before the deaths: Ctrl-C reaches the nodes too
            return "aborted", "interrupted"
        for name, ended in procs.items():
            how = ended()
            if how is not None:
                return "aborted", f"{name} died ({how})"
        if time.monotonic() > deadline:
            return "aborted", f"no result within {timeout_s:.0f} s"
        time.sleep(0.05)


