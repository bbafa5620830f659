"""Shared helpers of the ROS tests: child-process environments and an in-process probe node."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import threading
import time
from collections.abc import Callable

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile

from tamp_planner.ros.interface import SENSOR_QOS

START_TIMEOUT_S = 30.0  #: node start-up plus discovery, generous for a loaded machine

Starter = Callable[..., subprocess.Popen]


def ros_env(domain: int) -> dict[str, str]:
    """Environment for a ROS subprocess on ``domain``, discovery limited to localhost."""
    env = dict(os.environ)
    env.update(ROS_DOMAIN_ID=str(domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               PYTHONUNBUFFERED="1")
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    return env



class Probe:
    """An in-process node on its own context that records what it hears, with the
    monotonic time of arrival, and can publish."""

    def __init__(self, domain: int) -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain)
        self.node = Node("test_probe", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.lock = threading.Lock()
        self.heard: dict[str, list[tuple[float, object]]] = {}
        self._subscriptions: dict[str, object] = {}
        self._thread = threading.Thread(target=self.executor.spin, daemon=True)
        self._thread.start()

    def listen(self, msg_type: type, topic: str, qos: QoSProfile = SENSOR_QOS) -> None:
        """Record every message on topic as (arrival time, msg)."""
        self.heard[topic] = []

        def record(msg: object) -> None:
            with self.lock:
                self.heard[topic].append((time.monotonic(), msg))

        self._subscriptions[topic] = self.node.create_subscription(msg_type, topic, record, qos)

    def publisher_count(self, topic: str) -> int:
        """Publishers matched (not just discovered) by the subscription to topic."""
        return self._subscriptions[topic].get_publisher_count()

    def wait_matched(self, topic: str, timeout_s: float = START_TIMEOUT_S) -> None:
        """Wait until the subscription on topic has a matched publisher."""
        deadline = time.monotonic() + timeout_s
        while self._subscriptions[topic].get_publisher_count() < 1:
            assert time.monotonic() < deadline, f"no publisher matched on {topic}"
            time.sleep(0.02)

    def messages(self, topic: str, since: float = -math.inf) -> list[tuple[float, object]]:
        """(arrival time, msg) on topic that arrived at or after `since`."""
        with self.lock:
            return [(t, m) for t, m in self.heard[topic] if t >= since]

    def wait_for(self, topic: str, count: int = 1, timeout_s: float = START_TIMEOUT_S) -> None:
        """Wait until count messages were heard on topic."""
        deadline = time.monotonic() + timeout_s
        while len(self.messages(topic)) < count:
            assert time.monotonic() < deadline, f"fewer than {count} messages on {topic}"
            time.sleep(0.02)

    def close(self) -> None:
        """Stop spinning and shut the context down."""
        self.executor.shutdown(timeout_sec=2.0)
        self._thread.join(timeout=5.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)



def wait_matched(pub, timeout_s: float = START_TIMEOUT_S) -> None:
    """Wait until a publisher has a matched subscription."""
    deadline = time.monotonic() + timeout_s
    while pub.get_subscription_count() < 1:
        assert time.monotonic() < deadline, "no subscriber matched"
        time.sleep(0.02)


