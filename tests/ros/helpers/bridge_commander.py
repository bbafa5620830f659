"""Velocity commander for the sim-bridge tests (not a test module).

Streams geometry_msgs/TwistStamped (frame `table`) on /tamp/cmd_vel at --rate Hz with
linear (--vx, --vy) m/s, until killed or --duration s have passed. Prints "streaming" on
stdout once the bridge's subscription has matched (10 s at most), then starts.
"""

from __future__ import annotations

import argparse
import signal
import sys
import time

import rclpy
from geometry_msgs.msg import TwistStamped
from rclpy.clock import Clock, ClockType
from rclpy.context import Context
from rclpy.node import Node

from tamp_planner.ros.interface import CMD_VEL, COMMAND_QOS, twist_msg


def wait_for_subscriber(pub, timeout_s: float) -> bool:
    """Wait until the publisher has a matched subscription (False on timeout)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if pub.get_subscription_count() > 0:
            return True
        time.sleep(0.01)
    return False


def stream(node: Node, args: argparse.Namespace) -> None:
    """Publish the command on a fixed grid of 1/rate s for args.duration s."""
    pub = node.create_publisher(TwistStamped, CMD_VEL, COMMAND_QOS)
    if not wait_for_subscriber(pub, 10.0):
        print("bridge_commander: no subscriber after 10 s", file=sys.stderr, flush=True)
    print("streaming", flush=True)
    clock = Clock(clock_type=ClockType.SYSTEM_TIME)
    start, tick = time.monotonic(), 0
    while time.monotonic() - start < args.duration:
        pub.publish(twist_msg(args.vx, args.vy, 0.0, clock.now().to_msg()))
        tick += 1
        time.sleep(max(0.0, start + tick / args.rate - time.monotonic()))


def main() -> int:
    """Parse flags, stream, exit 0 (SIGTERM/SIGINT end it early, also with 0)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--domain", type=int, required=True)
    parser.add_argument("--vx", type=float, default=0.0, help="m/s")
    parser.add_argument("--vy", type=float, default=0.0, help="m/s")
    parser.add_argument("--rate", type=float, default=50.0, help="Hz")
    parser.add_argument("--duration", type=float, default=60.0, help="s")
    args = parser.parse_args()
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    context = Context()
    rclpy.init(context=context, domain_id=args.domain)
    node = Node("bridge_commander", context=context)
    try:
        stream(node, args)
    except KeyboardInterrupt:
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    return 0


if __name__ == "__main__":
    sys.exit(main())
