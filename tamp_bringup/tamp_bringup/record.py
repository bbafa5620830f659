"""Record every topic of a ROS 2 graph to an MCAP file in the ros2 profile (like rosbag2).

Script::

    python bringup_scripts/record.py --out FILE.mcap [--domain ID] [--exclude REGEX]

    python bringup_scripts/record.py --out FILE.mcap --scene SCENE.yaml   # a run of the stack

Library: :class:`Recorder` records through a node you own and spin; :func:`spawn_recorder`
and :func:`stop_recorder` run this script as a subprocess.

What it holds from the first message: with ``--scene`` (as bringup runs it) the recorder
subscribes up front, before any node of the run exists, to every topic of the stack's topic
table (``tamp_planner.ros.interface.stack_topics``: the scene's motion-capture topics, the
robot's, the planner's commands, plan and status, ``/clock``, the driver's diagnostics), each
with the QoS its publishers offer: best effort for sensor data, reliable for commands,
reliable and transient-local for ``/tamp/plan`` and ``/tamp/status`` (so their history is
delivered to it whenever it matches). Those subscriptions are never re-created (a re-created
subscription drops what arrives before it matches again). Topics outside the table are still
discovered by polling the graph every 0.2 s. The first message of each topic is announced on
stdout (``heard TOPIC``), which bringup waits for before it starts the planner. After SIGINT
or SIGTERM it keeps serving its subscriptions for ``drain_s`` (0.3 s) before it closes the
file, so the last messages of stopping nodes are kept.

File layout: schema encoding ``ros2msg`` (full concatenated definition), message encoding
``cdr``, channel metadata ``offered_qos_profiles`` (+ ``topic_type_hash``), log time =
publish time = receive time (ns since the Unix epoch). Writes are chunked (uncompressed);
every ``flush_period_s`` (0.5 s) the open chunk is closed, written and the file is fsync'ed, so
a SIGKILL loses at most the messages received in the last ``flush_period_s``. SIGINT and
SIGTERM close the file cleanly (summary and footer). A write that fails (a full disk)
ends the recording at once: the chunks written so far decode, the reason goes to stdout
(``error: ...``) and stderr, and the exit status is 1.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import rclpy
from mcap.writer import CompressionType, Writer
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from tamp_planner.ros.priority import raise_priority

from .mcap_profile import (
    DefinitionNotFoundError,
    message_definition,
    qos_to_yaml,
    resolve_message_class,
    type_hash_string,
)

HEARD = "heard "  #: stdout prefix of the first message of a topic
ERROR = "error: "  #: stdout prefix of why the recording stopped early
RECORDER_NICE = -5  #: its niceness where the system allows (the loops that stop the robot: -10)
STOPPING = "stopping"  #: stdout line: a stop signal came, the file closes after the drain
DRAIN_S = 0.3  #: s the recorder keeps serving its subscriptions after a stop signal
NODE_NAME = "mcap_recorder"
SUBSCRIPTION_DEPTH = 100
CHUNK_SIZE = 1024 * 1024  # bytes; a chunk is also closed every flush period


@dataclass
class _Topic:
    """Book-keeping for one recorded topic."""

    name: str
    type_name: str
    msg_class: Any
    channel_id: int | None  # None until the first message (a topic known up front)
    subscription: Any = None
    fixed: bool = False  # subscribed up front with the stack's QoS: never re-subscribed
    offered: Any = None  # the QoS its publishers offer, for the channel metadata
    qos_key: tuple[int, int] = (0, 0)  # (reliability, durability) of the subscription
    publisher_count: int = 0
    count: int = 0


def matching_qos(offered: QoSProfile, depth: int = SUBSCRIPTION_DEPTH) -> QoSProfile:
    """The subscription QoS that matches a publisher offering ``offered``: the same
    reliability and durability (transient-local history is delivered), keep-last ``depth``."""
    return QoSProfile(depth=depth, reliability=offered.reliability,
                      durability=offered.durability)


def subscription_qos(endpoint_infos: list[Any], depth: int = SUBSCRIPTION_DEPTH) -> QoSProfile:
    """Return a subscription QoS compatible with every publisher in ``endpoint_infos``.

    Reliable only if all publishers are reliable, transient-local only if all are (the rule of
    rosbag2's ``adapt_request_to_offers``); keep-last ``depth``.
    """
    profiles = [info.qos_profile for info in endpoint_infos]
    reliable = bool(profiles) and all(
        p.reliability == ReliabilityPolicy.RELIABLE for p in profiles)
    latched = bool(profiles) and all(
        p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in profiles)
    return QoSProfile(
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


class Recorder:
    """Records every topic visible to ``node`` into the MCAP file ``path``.

    The caller spins ``node``; the recorder adds two timers to it: a graph poll every
    ``poll_period_s`` (new topics are subscribed as they appear, once they have a publisher)
    and a flush every ``flush_period_s``. Call :meth:`close` to finish the file.

    :param node: node used for graph queries, subscriptions and timers.
    :param path: output file (parent directories are created).
    :param exclude: regex; topics that fully match it are not recorded.
    :param flush_period_s: max. seconds between chunk flush + fsync (bounds SIGKILL loss).
    :param poll_period_s: seconds between graph polls.
    :param known: topics (``tamp_planner.ros.interface.Topic``) to subscribe to up front.
    :param on_first: called with a topic's name on its first recorded message.
    :param live: a `live.LiveServer` that gets every channel and message as the file does
        (same topic, schema, encoding, metadata, bytes and log time), or None.
    """

    def __init__(self, node: Node, path: str | os.PathLike[str], exclude: str | None = None,
                 flush_period_s: float = 0.5, poll_period_s: float = 0.2,
                 known: Iterable[Any] = (), on_first: Callable[[str], None] | None = None,
                 live: Any = None) -> None:
        self._node = node
        self.path = Path(path)
        self._exclude = re.compile(exclude) if exclude else None
        self._flush_period_s = flush_period_s
        self._lock = threading.Lock()
        self._topics: dict[str, _Topic] = {}
        self._schema_ids: dict[str, int] = {}
        self._definitions: dict[str, str] = {}  # type name -> full definition
        self._skipped: set[str] = set()
        self._closed = False
        self.error: str | None = None  #: why recording stopped early (a failed write)
        self._on_first = on_first
        self._live = live
        self._live_channels: dict[int, Any] = {}  # MCAP channel id -> live channel
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "wb")  # closed in close()
        self._writer = Writer(self._file, chunk_size=CHUNK_SIZE,
                              compression=CompressionType.NONE)
        self._writer.start(profile="ros2", library="tamp tamp_bringup.record")
        self._last_flush = time.monotonic()
        self._timers = [node.create_timer(poll_period_s, self.poll),
                        node.create_timer(flush_period_s, self.flush)]
        for topic in known:
            if not (self._exclude and self._exclude.fullmatch(topic.name)):
                self._add_known(topic.name, topic.type_name, topic.qos)
        self.poll()

    @property
    def counts(self) -> dict[str, int]:
        """Messages written so far, per topic."""
        return {name: topic.count for name, topic in sorted(self._topics.items())}

    def poll(self) -> None:
        """Subscribe to topics that appeared since the last poll; adapt QoS to new publishers."""
        if self._closed:
            return
        for name, types in self._node.get_topic_names_and_types():
            if name in self._skipped or (self._exclude and self._exclude.fullmatch(name)):
                continue
            if name in self._topics:
                self._refresh_subscription(self._topics[name])
            else:
                self._add_topic(name, types)

    def _warn(self, text: str) -> None:
        self._node.get_logger().warning(text)

    def _resolve(self, name: str, type_name: str) -> tuple[Any, str] | None:
        """(message class, full definition) of a type, or None (skipped with a warning)."""
        try:
            return resolve_message_class(type_name), message_definition(type_name)
        except (ImportError, DefinitionNotFoundError, OSError) as err:
            self._warn(f"skipping {name}: cannot resolve type {type_name}: {err}")
            self._skipped.add(name)
            return None

    def _schema(self, type_name: str, definition: str) -> int:
        """The schema id of a type, registered once (call with the lock held)."""
        schema_id = self._schema_ids.get(type_name)
        if schema_id is None:
            schema_id = self._writer.register_schema(type_name, "ros2msg", definition.encode())
            self._schema_ids[type_name] = schema_id
            self._definitions[type_name] = definition
        return schema_id

    def _add_known(self, name: str, type_name: str, offered: QoSProfile) -> None:
        """Subscribe up front to a topic of the stack with the QoS its publishers offer; its
        channel is registered at its first message, with the publishers then seen."""
        resolved = self._resolve(name, type_name)
        if resolved is None:
            return
        msg_class, definition = resolved
        with self._lock:
            self._schema(type_name, definition)
        topic = _Topic(name, type_name, msg_class, None, fixed=True, offered=offered)
        self._topics[name] = topic
        topic.subscription = self._node.create_subscription(
            msg_class, name, lambda data, t=topic: self._on_message(t, data),
            matching_qos(offered), raw=True)

    def _channel(self, topic: str, type_name: str, metadata: dict[str, str]) -> int:
        """Register a channel in the file, and on the live view if there is one (lock
        held); return its id."""
        schema_id = self._schema_ids[type_name]
        channel_id = self._writer.register_channel(topic, "cdr", schema_id, metadata)
        if self._live is not None:
            self._live_channels[channel_id] = self._live.channel(
                topic, type_name, self._definitions[type_name], metadata)
        return channel_id

    def _register_channel(self, topic: _Topic) -> int:
        """The channel of a topic known up front, at its first message (lock held)."""
        infos = [i for i in self._node.get_publishers_info_by_topic(topic.name)
                 if i.topic_type == topic.type_name]
        metadata = {"offered_qos_profiles": qos_to_yaml(infos or [topic.offered])}
        if infos:
            metadata["topic_type_hash"] = type_hash_string(infos[0].topic_type_hash)
        topic.channel_id = self._channel(topic.name, topic.type_name, metadata)
        return topic.channel_id

    def _add_topic(self, name: str, types: list[str]) -> None:
        """Create the channel (and schema) for ``name`` and subscribe, or skip it with a warning."""
        infos = self._node.get_publishers_info_by_topic(name)
        if not infos:
            return  # nothing to record until someone publishes
        type_name = types[0]
        if len(types) > 1:
            self._warn(f"{name} has several types {types}; recording {type_name}")
        resolved = self._resolve(name, type_name)
        if resolved is None:
            return
        msg_class, definition = resolved
        infos = [i for i in infos if i.topic_type == type_name] or infos
        metadata = {"offered_qos_profiles": qos_to_yaml(infos),
                    "topic_type_hash": type_hash_string(infos[0].topic_type_hash)}
        with self._lock:
            self._schema(type_name, definition)
            channel_id = self._channel(name, type_name, metadata)
        topic = _Topic(name, type_name, msg_class, channel_id,
                       publisher_count=self._node.count_publishers(name))
        self._topics[name] = topic
        self._subscribe(topic, infos)

    def _refresh_subscription(self, topic: _Topic) -> None:
        """Re-subscribe if publishers changed so that the current QoS no longer fits them all
        (not a topic known up front: its QoS is the stack's)."""
        if topic.fixed:
            return
        count = self._node.count_publishers(topic.name)
        if count == topic.publisher_count:
            return
        topic.publisher_count = count
        infos = [i for i in self._node.get_publishers_info_by_topic(topic.name)
                 if i.topic_type == topic.type_name]
        if infos:
            self._subscribe(topic, infos)

    def _subscribe(self, topic: _Topic, infos: list[Any]) -> None:
        """(Re)create the raw subscription of ``topic`` with a QoS matching ``infos``."""
        qos = subscription_qos(infos)
        key = (int(qos.reliability), int(qos.durability))
        if topic.subscription is not None and key == topic.qos_key:
            return
        if topic.subscription is not None:
            self._node.destroy_subscription(topic.subscription)
        topic.qos_key = key
        topic.subscription = self._node.create_subscription(
            topic.msg_class, topic.name, lambda data, t=topic: self._on_message(t, data),
            qos, raw=True)

    def _on_message(self, topic: _Topic, data: bytes) -> None:
        """Write one received message (serialized CDR) with log/publish time = now (ns)."""
        now_ns = time.time_ns()
        with self._lock:
            if self._closed:
                return
            first = topic.count == 0
            channel = topic.channel_id
            if channel is None:
                channel = self._register_channel(topic)
            try:
                self._writer.add_message(channel, log_time=now_ns, data=data,
                                         publish_time=now_ns, sequence=topic.count)
            except OSError as exc:
                self._fail(exc)
                return
            topic.count += 1
            if self._live is not None:  # never waits for a client (queued, or dropped)
                self._live_channels[channel].log(data, log_time=now_ns)
        if first and self._on_first is not None:
            self._on_first(topic.name)
        if time.monotonic() - self._last_flush >= self._flush_period_s:
            self.flush()

    def flush(self) -> None:
        """Close the open chunk, write it out and fsync the file."""
        with self._lock:
            if self._closed:
                return
            try:
                self._writer.flush()
                self._file.flush()  # Python's buffer too, or a SIGKILL could lose its tail
                os.fsync(self._file.fileno())
            except OSError as exc:
                self._fail(exc)
            self._last_flush = time.monotonic()

    def _fail(self, exc: OSError) -> None:
        """A write failed (a full disk, most often): stop recording, keep what is on disk
        (every chunk written before decodes) and say why (lock held)."""
        self._closed = True
        self.error = f"cannot write {self.path}: {exc.strerror or exc}"

    def close(self) -> dict[str, int]:
        """Stop recording, write summary and footer, close the file; return counts per topic."""
        with self._lock:
            if self._file.closed:
                return self.counts
            failed, self._closed = self._closed, True
        for timer in self._timers:
            self._node.destroy_timer(timer)
        for topic in self._topics.values():
            if topic.subscription is not None:
                self._node.destroy_subscription(topic.subscription)
        try:
            if not failed:
                self._writer.finish()
                self._file.flush()
                os.fsync(self._file.fileno())
        except OSError as exc:
            self._fail(exc)
        finally:
            try:
                self._file.close()
            except OSError:  # the unwritten buffer of a full disk
                pass
        return self.counts


def summary_line(path: Path, counts: dict[str, int]) -> str:
    """One-line summary: total and per-topic message counts."""
    per_topic = ", ".join(f"{name}={count}" for name, count in counts.items()) or "no topics"
    return f"recorded {sum(counts.values())} messages to {path}: {per_topic}"


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """Parse the command line."""
    parser = argparse.ArgumentParser(description="Record all ROS 2 topics to an MCAP file.")
    parser.add_argument("--out", required=True, help="output .mcap file")
    parser.add_argument("--domain", type=int, default=None, help="ROS_DOMAIN_ID to use")
    parser.add_argument("--exclude", default=None,
                        help="regex; topics that fully match it are not recorded")
    parser.add_argument("--scene", default=None,
                        help="scene YAML of a run of the stack: subscribe up front to its "
                             "topics (tamp_planner.ros.interface.stack_topics)")
    parser.add_argument("--live", default=None, metavar="[HOST:]PORT",
                        help="also serve every recorded message to Foxglove clients "
                             "(live.LiveServer; default host 127.0.0.1)")
    parser.add_argument("--drain", type=float, default=DRAIN_S,
                        help="seconds to keep recording after a stop signal (default 0.3)")
    return parser.parse_args(argv)


def _known_topics(scene_file: str | None) -> list[Any]:
    """The stack's topics for a scene file (none without one)."""
    if not scene_file:
        return []
    from tamp_planner.ros.interface import stack_topics
    from tamp_planner.scene import load_scene

    return stack_topics(o.name for o in load_scene(scene_file).objects)


def _live_server(address: str | None) -> Any:
    """The live view's server for --live, or None."""
    if address is None:
        return None
    from .live import LiveServer, parse_address

    host, port = parse_address(address)
    return LiveServer(host, port, name="tamp run")


def _announce(name: str) -> None:
    print(f"{HEARD}{name}", flush=True)


def main(argv: list[str] | None = None) -> int:
    """Record until SIGINT or SIGTERM; return the exit code."""
    args = parse_args(argv)
    # the evidence: above a busy machine (its DDS threads, made by rclpy.init, inherit it)
    raise_priority(RECORDER_NICE)
    try:
        live = _live_server(args.live)
    except ValueError as exc:  # live.LiveError: the port is taken, a bad address
        print(f"{ERROR}{exc}", flush=True)
        print(f"record: error: {exc}", file=sys.stderr)
        return 1
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    context = Context()
    rclpy.init(context=context, domain_id=args.domain,
               signal_handler_options=SignalHandlerOptions.NO)
    node = Node(NODE_NAME, context=context, enable_rosout=False,
                start_parameter_services=False)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    recorder = Recorder(node, args.out, exclude=args.exclude,
                        known=_known_topics(args.scene), on_first=_announce, live=live)
    print(f"recording to {recorder.path.resolve()}", flush=True)
    try:
        while not stop.is_set() and recorder.error is None:
            executor.spin_once(timeout_sec=0.1)
        if recorder.error is None:
            print(STOPPING, flush=True)
        drain_until = time.monotonic() + args.drain
        while time.monotonic() < drain_until and recorder.error is None:
            executor.spin_once(timeout_sec=0.02)
    finally:
        counts = recorder.close()
        if live is not None:
            live.close()
        print(summary_line(recorder.path, counts), flush=True)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    if recorder.error is not None:  # on stdout too: bringup reads it, and names it
        print(f"{ERROR}{recorder.error}; the file holds the run up to there", flush=True)
        print(f"record: error: {recorder.error}", file=sys.stderr)
        return 1
    return 0


def spawn_recorder(out: str | os.PathLike[str], domain_id: int | None = None,
                   exclude: str | None = None, env: dict[str, str] | None = None,
                   scene: str | os.PathLike[str] | None = None, live: str | None = None,
                   **popen_kwargs: Any) -> subprocess.Popen:
    """Start this script as a subprocess (same interpreter); stop it with :func:`stop_recorder`.
    scene: record a run of the stack on it from its first message (``--scene``); live:
    serve it to Foxglove clients on this [HOST:]PORT (``--live``)."""
    cmd = [sys.executable, "-m", "tamp_bringup.record", "--out", str(out)]
    if domain_id is not None:
        cmd += ["--domain", str(domain_id)]
    if exclude:
        cmd += ["--exclude", exclude]
    if scene:
        cmd += ["--scene", str(scene)]
    if live:
        cmd += ["--live", live]
    return subprocess.Popen(cmd, env=env, **popen_kwargs)


def stop_recorder(proc: subprocess.Popen, timeout_s: float = 10.0) -> int:
    """SIGINT the recorder and wait ``timeout_s`` for it to close the file; SIGKILL after that."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        return proc.wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        return proc.wait()


if __name__ == "__main__":
    sys.exit(main())
