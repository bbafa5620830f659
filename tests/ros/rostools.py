"""Shared helpers of the ROS tests: each test's own ROS domains, child-process environments
and an in-process probe node.

Domains. A test names its domains by fixed numbers (20, 60, ...: names, unique within the
test). `ros_domain(n)` turns such a name into a ROS domain id of this test alone, taken on
first use and held until the test ends (conftest's autouse fixture calls
`DOMAINS.release()`), so that two test runs on one machine, or a test run beside a real
bringup, never share a domain. `ros_env(n)`, `Probe(n)` and conftest's `procs(..., n, ...)`
and `probe_on(n)` map the name themselves; a script's own `--domain` takes
`ros_domain(n)`, bringup's takes `bringup_domain(n)`.

How an id is taken: the ids are bringup's (1-101, `bringup.DOMAIN_IDS`), and a test holds
two lock files per id (flock): bringup's own (`tamp-ros-domain-<id>.lock` in the temp
directory, so a bringup that picks a free domain never picks a test's) and the tests'
(`tamp-test-domain-<id>.lock`, so no other test run takes it). The search runs from 101
down (bringup's runs up from 1) and passes over ids that a test let go in the last QUIET_S
seconds (the participants of a killed node linger in discovery for a while). bringup
given `--domain` takes that id's lock itself and exits 2 if it is held, so
`bringup_domain(n)` lets go of bringup's lock of the id (the tests' lock stays held, so no
other test run can take it in between) for the bringup to take.
"""

from __future__ import annotations

import fcntl
import math
import os
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import IO

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import QoSProfile

from tamp_planner.ros.interface import SENSOR_QOS

START_TIMEOUT_S = 30.0  #: node start-up plus discovery, generous for a loaded machine

Starter = Callable[..., subprocess.Popen]


DOMAIN_IDS = range(1, 102)  #: as bringup's: the ids ROS 2 allows on Linux, but 0
QUIET_S = 30.0  #: an id let go this recently is taken only when no other is free


class DomainAllocator:
    """Hands out ROS domain ids held by this test run alone (see the module docstring)."""

    def __init__(self, lock_dir: str | None = None) -> None:
        self.lock_dir = Path(lock_dir or tempfile.gettempdir())
        self._lock = threading.Lock()
        self._ids: dict[int, int] = {}  #: the test's name for a domain -> the id it holds
        self._files: dict[int, list[IO[str] | None]] = {}  #: id -> [tests' lock, bringup's]

    def _path(self, kind: str, domain: int) -> Path:
        return self.lock_dir / f"tamp-{kind}-domain-{domain}.lock"

    def _flock(self, path: Path) -> IO[str] | None:
        """The open file, locked; None if another process holds it."""
        f = open(path, "a")  # held until release()
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            return None
        return f

    def _quiet(self, domain: int) -> bool:
        try:
            return time.time() - self._path("test", domain).stat().st_mtime > QUIET_S
        except OSError:
            return True

    def _take(self) -> int:
        ids = [d for d in reversed(DOMAIN_IDS) if d not in self._files]
        for domain in [d for d in ids if self._quiet(d)] + [d for d in ids if not self._quiet(d)]:
            ours = self._flock(self._path("test", domain))
            if ours is None:
                continue
            bringups = self._flock(self._path("ros", domain))
            if bringups is None:  # a bringup runs on it
                ours.close()
                continue
            self._files[domain] = [ours, bringups]
            return domain
        raise RuntimeError("no free ROS domain id for this test")

    def domain(self, name: int) -> int:
        """The id this test holds for its domain `name`, taken on first use."""
        with self._lock:
            if name not in self._ids:
                self._ids[name] = self._take()
            return self._ids[name]

    def for_bringup(self, name: int) -> int:
        """The id of `name`, with bringup's lock on it let go, for bringup --domain."""
        domain = self.domain(name)
        with self._lock:
            files = self._files[domain]
            if files[1] is not None:
                files[1].close()
                files[1] = None
        return domain

    def release(self) -> None:
        """Let every id go (at the end of a test); each is left alone for QUIET_S."""
        with self._lock:
            for domain, files in self._files.items():
                os.utime(self._path("test", domain))
                for f in files:
                    if f is not None:
                        f.close()
            self._files.clear()
            self._ids.clear()


DOMAINS = DomainAllocator()


def ros_domain(name: int) -> int:
    """The ROS domain id this test holds for its domain `name` (a script's --domain)."""
    return DOMAINS.domain(name)


def bringup_domain(name: int) -> str:
    """bringup's `--domain` argument for the test's domain `name` (see the docstring)."""
    return str(DOMAINS.for_bringup(name))


def ros_env(domain: int) -> dict[str, str]:
    """Environment for a ROS subprocess on the test's domain ``domain``, discovery limited
    to localhost."""
    env = dict(os.environ)
    env.update(ROS_DOMAIN_ID=str(ros_domain(domain)), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               PYTHONUNBUFFERED="1")
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    return env



class Probe:
    """An in-process node on its own context, on the test's domain `domain`, that records
    what it hears, with the monotonic time of arrival, and can publish."""

    def __init__(self, domain: int) -> None:
        self.context = Context()
        rclpy.init(context=self.context, domain_id=ros_domain(domain))
        self.node = Node("test_probe", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.lock = threading.Lock()
        self.heard: dict[str, list[tuple[float, object]]] = {}
        self._subscriptions: dict[str, object] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        """Spin until close(): the executor is shut down only once this has returned (shut
        down under a running spin, its guard condition went away under it: rclpy's
        InvalidHandle in the spin thread)."""
        while not self._stop.is_set() and self.context.ok():
            self.executor.spin_once(timeout_sec=0.05)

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
        self._stop.set()
        self._thread.join(timeout=5.0)
        self.executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)



def wait_matched(pub, timeout_s: float = START_TIMEOUT_S) -> None:
    """Wait until a publisher has a matched subscription."""
    deadline = time.monotonic() + timeout_s
    while pub.get_subscription_count() < 1:
        assert time.monotonic() < deadline, "no subscriber matched"
        time.sleep(0.02)


