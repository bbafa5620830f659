"""One `main` for every node of the stack, and the executor loop they share.

`run_node(name, make, args)`:
- Fast DDS publishes asynchronously (PUBLICATION_MODE) unless the environment says
  otherwise: a publish does not wait on a reader that stopped reading (a stall at a
  peer's death remains: docs/ros.md, "Reliability");
- `rclpy.init` with rclpy's own signal handlers off; a malformed `--ros-args` (rcl
  refuses it) is one line on stderr and exit 2;
- SIGINT and SIGTERM set the stop event that `make(stop)` was given;
- a `ParamError` from building the node is one line on stderr and exit 2;
- the node's callbacks run on one executor thread (`spin_until`) until stop is set or
  rclpy shuts down; then the node's `shutdown()`, and its `exit_code()` is returned.
"""

from __future__ import annotations

import os
import re
import signal
import sys
import tempfile
import threading
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

from .params import ParamError
from .priority import raise_priority, restore_priority


def _spin(executor: SingleThreadedExecutor) -> None:
    raise_priority()  # the callbacks that latch, and the timers that stream, commands
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass


def spin_until(node: Node, stop: threading.Event, shutdown: Callable[[], None]) -> None:
    """Serve the node's callbacks on one executor thread until `stop` is set or rclpy shuts
    down; then `shutdown()` (the node's own stop), the executor, the node and rclpy.

    One SingleThreadedExecutor thread: at 240 poses/s it costs 18% of a core against 39%
    for a MultiThreadedExecutor, CPU the planner's rollouts then get. It runs at raised
    priority (`priority.raise_priority`): on a busy machine the commands still stream at
    their rate and the watchdogs still see them; the planner's rollouts do not inherit it."""
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    spinner = threading.Thread(target=_spin, args=(executor,), daemon=True)
    spinner.start()
    try:
        while rclpy.ok() and not stop.wait(0.1):
            pass
    finally:
        shutdown()
        executor.shutdown(timeout_sec=2.0)
        spinner.join(timeout=2.0)
        node.destroy_node()
        rclpy.try_shutdown()


#: Fast DDS publishes from a thread of its own (rmw_fastrtps' ASYNCHRONOUS mode): a publish
#: returns once the message is queued. In its default (SYNCHRONOUS) mode a publish to a
#: reader that stopped reading and was killed waited for it about 1 s, holding the GIL: the
#: sim bridge's physics thread, and every other thread of the node, stood still
#: (docs/ros.md, "Reliability"). It does not remove a 3-4 s stall of the sim bridge at a
#: planner's SIGKILL, about 1 run in 80 (the same section).
PUBLICATION_MODE = ("RMW_FASTRTPS_PUBLICATION_MODE", "ASYNCHRONOUS")


def use_stack_middleware(env: dict[str, str] | os._Environ = os.environ) -> None:
    """Set the stack's Fast DDS publication mode (PUBLICATION_MODE) in `env`, unless it is
    set there already. Before rclpy.init."""
    env.setdefault(*PUBLICATION_MODE)


def _init(args: list[str] | None) -> str | None:
    """rclpy.init; None, or why rcl refused the arguments (one line). rcl's own log line
    about it goes to a scratch file rather than the terminal; on success whatever rcl said
    is passed on."""
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as scratch:
        os.dup2(scratch.fileno(), 2)
        try:
            rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
            problem = None
        except RuntimeError as exc:  # RCLError: a malformed --ros-args
            text = str(exc).strip().splitlines()[0] if str(exc).strip() else repr(exc)
            problem = re.sub(r"(, at \S+:\d+)+$", "", text)
        finally:
            os.dup2(saved, 2)
            os.close(saved)
        if problem is None:
            scratch.seek(0)
            os.write(2, scratch.read())
    return problem


def run_node(name: str, make: Callable[[threading.Event], Node], args: list[str] | None = None
             ) -> int:
    """Build the node with make(stop) and serve it until SIGINT/SIGTERM (see the module
    docstring). Returns the exit status: 0, 1 (the node's own fault) or 2 (bad arguments)."""
    use_stack_middleware()
    problem = _init(args)
    if problem is not None:
        print(f"{name}: error: bad ROS arguments: {problem}", file=sys.stderr)
        return 2
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    raise_priority()  # the DDS threads made with the node inherit it (priority.py)
    try:
        node = make(stop)
    except ParamError as exc:
        print(f"{name}: error: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    finally:
        restore_priority()  # the main thread only waits
    spin_until(node, stop, node.shutdown)  # type: ignore[attr-defined]
    return node.exit_code()  # type: ignore[attr-defined]


def init_node(node: Node, name: str) -> None:
    """Node.__init__ of `node` as `name`, every parameter it was given declared from its
    override (command line or params file). A parameter given no value rclpy can declare
    (an empty list) is a ParamError naming it, not rclpy's ValueError."""
    try:
        Node.__init__(node, name, automatically_declare_parameters_from_overrides=True)
    except ValueError:
        given = getattr(node, "_parameter_overrides", {})
        unset = [n for n, p in given.items() if p.type_ is Parameter.Type.NOT_SET]
        if not unset:
            raise
        raise ParamError(unset[0], "has no value a ROS parameter can hold (an empty "
                                   "list?)") from None


def given_params(node: Node) -> dict[str, object]:
    """Every parameter given to a node built with automatically_declare_parameters_from_
    overrides (command line or params file), by name."""
    names = node.list_parameters([], 0).names
    return {n: node.get_parameter(n).value for n in names}
