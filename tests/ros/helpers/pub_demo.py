"""Demo publisher for the record/replay tests (not a test module).

Publishes geometry_msgs/PoseStamped on ``/optitrack/box/pose`` (sensor-data QoS, 100 Hz,
``pose.position.x`` = counter) and diagnostic_msgs/DiagnosticArray on ``/tamp/status``
(reliable, 10 Hz, ``status[0].values[0]`` = ("counter", str(counter))) for ``--duration`` s.
With ``--log FILE`` it appends one line ``<topic> <counter> <time_ns>`` per message sent
(time.time_ns() just after publish()).
"""

from __future__ import annotations

import argparse
import signal
import sys
import time
from typing import TextIO

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from rclpy.signals import SignalHandlerOptions

POSE_TOPIC = "/optitrack/box/pose"
STATUS_TOPIC = "/tamp/status"
POSE_PERIOD_S = 0.01
STATUS_EVERY = 10  # one status per 10 poses -> 10 Hz


def make_pose(counter: int, stamp_ns: int) -> PoseStamped:
    """PoseStamped with the counter in pose.position.x."""
    msg = PoseStamped()
    msg.header.frame_id = "table"
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    msg.pose.position.x = float(counter)
    msg.pose.orientation.w = 1.0
    return msg


def make_status(counter: int, stamp_ns: int) -> DiagnosticArray:
    """DiagnosticArray whose first status carries ("counter", str(counter))."""
    msg = DiagnosticArray()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    status = DiagnosticStatus(name="demo", message="running")
    status.values.append(KeyValue(key="counter", value=str(counter)))
    msg.status.append(status)
    return msg


def wait_for_subscribers(publishers: list, count: int, timeout_s: float) -> bool:
    """Wait until every publisher has ``count`` matched subscriptions (False on timeout)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if all(p.get_subscription_count() >= count for p in publishers):
            return True
        time.sleep(0.02)
    return False


def publish_loop(node: Node, args: argparse.Namespace, log: TextIO | None) -> None:
    """Publish both topics on a fixed 100 Hz schedule for ``args.duration`` seconds."""
    pose_pub = node.create_publisher(PoseStamped, POSE_TOPIC, qos_profile_sensor_data)
    status_pub = node.create_publisher(
        DiagnosticArray, STATUS_TOPIC, QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    if args.wait_subscribers > 0 and not wait_for_subscribers(
            [pose_pub, status_pub], args.wait_subscribers, 10.0):
        print("pub_demo: timed out waiting for subscribers", file=sys.stderr, flush=True)
    start = time.monotonic()
    tick = 0
    while time.monotonic() - start < args.duration:
        pose_pub.publish(make_pose(tick, time.time_ns()))
        _log(log, POSE_TOPIC, tick)
        if tick % STATUS_EVERY == 0:
            status_pub.publish(make_status(tick // STATUS_EVERY, time.time_ns()))
            _log(log, STATUS_TOPIC, tick // STATUS_EVERY)
        tick += 1
        time.sleep(max(0.0, start + tick * POSE_PERIOD_S - time.monotonic()))
    status_pub.wait_for_all_acked(Duration(seconds=2))


def _log(log: TextIO | None, topic: str, counter: int) -> None:
    if log is not None:
        log.write(f"{topic} {counter} {time.time_ns()}\n")
        log.flush()


def main() -> int:
    """Parse flags, publish, exit 0 (SIGTERM/SIGINT end it early, also with 0)."""
    args = parse_args()
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    context = Context()
    rclpy.init(context=context, domain_id=args.domain,
               signal_handler_options=SignalHandlerOptions.NO)
    node = Node("pub_demo", context=context)
    log = open(args.log, "a", encoding="utf-8") if args.log else None
    try:
        publish_loop(node, args, log)
    except KeyboardInterrupt:
        pass
    finally:
        if log is not None:
            log.close()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    return 0


def parse_args() -> argparse.Namespace:
    """Command line: --duration S, --log FILE, --domain ID, --wait-subscribers N."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=2.0, help="seconds to publish")
    parser.add_argument("--log", default=None, help="append '<topic> <counter> <ns>' lines")
    parser.add_argument("--domain", type=int, default=None)
    parser.add_argument("--wait-subscribers", type=int, default=0,
                        help="before publishing, wait (10 s max) for N subscribers per topic")
    return parser.parse_args()


if __name__ == "__main__":
    sys.exit(main())
