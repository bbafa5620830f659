"""Replay an MCAP file (ros2 profile) onto a ROS 2 graph with its original timing, types and QoS.

Script::

    python bringup_scripts/replay.py LOG.mcap [--rate R | --fast] [--topics T ...] [--domain ID]
        [--clock] [--wait-subscribers N] [--wait-timeout S]

    python bringup_scripts/replay.py LOG.mcap --live [[HOST:]PORT] [--rate R] [--once]

With ``--live`` the file is served to Foxglove instead (`live_playback`): open a connection
to ws://HOST:PORT (default 127.0.0.1:8765) and use its playback controls; nothing is
published on a ROS graph. It serves until Ctrl-C, or with ``--once`` until it has played
to the end.

Exit codes: 0 done (also for a truncated file, with a warning), 2 missing/unreadable file or
bad flag (one-line reason on stderr), 130 interrupted.

Library: :func:`read_messages` streams ``(topic, schema_name, qos_yaml, log_time_ns, data)``
tuples and sets ``.truncated`` when the file ends before its footer (recorder SIGKILLed).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NoReturn

from mcap.exceptions import UnsupportedCompressionError

from tamp_planner.cliargs import OneLineParser, fail
from tamp_planner.recording import MCAP_MAGIC, ChannelInfo, RecordedMessage, Recording

from .live import DEFAULT_HOST, DEFAULT_PORT, LiveError, check_free, parse_address
from .mcap_profile import qos_from_yaml, resolve_message_class

REPLAY_DEPTH = 100  # keep-last depth when the recorded history is unknown (remote endpoints)
CLOCK_TOPIC = "/clock"


class ReplayError(Exception):
    """The file cannot be replayed at all (missing, not MCAP, unsupported compression)."""


@dataclass
class MessageReader:
    """Iterable over the messages of an MCAP file as stored, in file order, tolerant of
    truncation (`tamp_planner.recording.Recording.raw`).

    After (or during) iteration: ``truncated`` is True when the file ended (or was damaged)
    before its footer, ``damage`` says what was found, ``channels`` maps channel id to
    :class:`ChannelInfo` for every channel seen, ``profile`` is the header's profile.
    Iterating again re-reads the file.

    :raises ReplayError: at construction if the file is missing or not an MCAP file.
    """

    path: Path
    topics: frozenset[str] | None = None
    truncated: bool = False
    damage: str = ""
    profile: str | None = None
    channels: dict[int, ChannelInfo] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.path = Path(self.path)
        try:
            with open(self.path, "rb") as handle:
                magic = handle.read(len(MCAP_MAGIC))
        except FileNotFoundError:
            raise ReplayError(f"no such file: {self.path}") from None
        except OSError as err:
            raise ReplayError(f"cannot read {self.path}: {err.strerror or err}") from None
        if magic != MCAP_MAGIC:
            raise ReplayError(f"not an MCAP file: {self.path}")

    def __iter__(self) -> Iterator[RecordedMessage]:
        return self._iterate(with_messages=True)

    def scan(self) -> dict[int, ChannelInfo]:
        """Read the whole file once without yielding; return the selected channels."""
        for _ in self._iterate(with_messages=False):
            pass
        return {cid: info for cid, info in self.channels.items()
                if self.topics is None or info.topic in self.topics}

    def _iterate(self, with_messages: bool) -> Iterator[RecordedMessage]:
        recording = Recording(self.path)
        try:
            for message in recording.raw(self.topics):
                if with_messages:
                    yield message
        except UnsupportedCompressionError as err:
            raise ReplayError(f"{self.path}: {err}") from None
        finally:
            self.truncated, self.damage = recording.truncated, recording.damage
            self.profile, self.channels = recording.profile, recording.channels


def read_messages(path: str | os.PathLike[str],
                  topics: list[str] | None = None) -> MessageReader:
    """Return an iterable of :class:`RecordedMessage` (topic, schema_name, qos_yaml,
    log_time_ns, data) for ``path``, restricted to ``topics`` if given.

    Its ``truncated`` attribute tells, once iterated, whether the file ended before its footer;
    every complete message before the damage is still yielded.

    :raises ReplayError: if the file is missing or not an MCAP file.
    """
    return MessageReader(Path(path), frozenset(topics) if topics else None)


# --------------------------------------------------------------------------------------------
# publishing
# --------------------------------------------------------------------------------------------

class _Player:
    """Publishers for the replayed topics (and /clock) on one node."""

    def __init__(self, node: Any, channels: dict[int, ChannelInfo], clock: bool) -> None:
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock

        self.node = node
        self.publishers: dict[str, Any] = {}
        self.counts: dict[str, int] = {}
        for info in channels.values():
            if info.topic in self.publishers or (clock and info.topic == CLOCK_TOPIC):
                continue
            self._add(info)
        self.clock_pub = node.create_publisher(
            Clock, CLOCK_TOPIC, QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
        ) if clock else None
        self._clock_class = Clock
        self._last_clock_ns = -1

    def _add(self, info: ChannelInfo) -> None:
        try:
            msg_class = resolve_message_class(info.schema_name)
            qos = qos_from_yaml(info.qos_yaml, default_depth=REPLAY_DEPTH)
        except (ImportError, ValueError, TypeError) as err:
            _warn(f"skipping {info.topic}: {err}")
            return
        self.publishers[info.topic] = self.node.create_publisher(msg_class, info.topic, qos)
        self.counts[info.topic] = 0

    def wait_for_subscribers(self, count: int, timeout_s: float) -> list[str]:
        """Wait until each publisher has ``count`` subscribers; return the topics still short."""
        deadline = time.monotonic() + timeout_s
        while True:
            short = [t for t, p in self.publishers.items() if p.get_subscription_count() < count]
            if not short or time.monotonic() >= deadline:
                return short
            time.sleep(0.02)

    def publish(self, message: RecordedMessage) -> None:
        """Publish /clock (if enabled and time moved on) and then the raw message."""
        publisher = self.publishers.get(message.topic)
        if publisher is None:
            return
        if self.clock_pub is not None and message.log_time_ns != self._last_clock_ns:
            clock = self._clock_class()
            clock.clock.sec, clock.clock.nanosec = divmod(message.log_time_ns, 1_000_000_000)
            self.clock_pub.publish(clock)
            self._last_clock_ns = message.log_time_ns
        publisher.publish(message.data)
        self.counts[message.topic] += 1

    def wait_for_acks(self, timeout_s: float) -> None:
        """Give reliable subscribers ``timeout_s`` to acknowledge everything sent."""
        from rclpy.duration import Duration

        deadline = time.monotonic() + timeout_s
        for publisher in self.publishers.values():
            remaining = max(0.0, deadline - time.monotonic())
            publisher.wait_for_all_acked(Duration(nanoseconds=int(remaining * 1e9)))


def play(reader: MessageReader, player: _Player, rate: float) -> None:
    """Publish every message, keeping the recorded log-time spacing divided by ``rate``.

    ``rate`` <= 0 publishes as fast as possible.
    """
    start_wall = time.monotonic()
    first_log_ns: int | None = None
    for message in reader:
        if first_log_ns is None:
            first_log_ns = message.log_time_ns
        if rate > 0:
            due = start_wall + (message.log_time_ns - first_log_ns) / 1e9 / rate
            delay = due - time.monotonic()
            if delay > 0:
                time.sleep(delay)
        player.publish(message)


# --------------------------------------------------------------------------------------------
# command line
# --------------------------------------------------------------------------------------------

def _fail(reason: str) -> NoReturn:
    fail("replay.py", reason)


def _warn(text: str) -> None:
    print(f"replay.py: warning: {text}", file=sys.stderr, flush=True)


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """Parse and check the command line (bad flags exit 2)."""
    parser = OneLineParser(tool="replay.py",
                           description="Replay an MCAP file recorded by record.py or rosbag2.")
    parser.add_argument("log", help="the .mcap file")
    parser.add_argument("--rate", type=float, default=1.0,
                        help="speed factor (2 = twice as fast); 0 = as fast as possible")
    parser.add_argument("--fast", action="store_true", help="as fast as possible (= --rate 0)")
    parser.add_argument("--topics", nargs="+", default=None, help="replay only these topics")
    parser.add_argument("--domain", type=int, default=None, help="ROS_DOMAIN_ID to use")
    parser.add_argument("--clock", action="store_true",
                        help="publish /clock (rosgraph_msgs/Clock) with the recorded log time")
    parser.add_argument("--wait-subscribers", type=int, default=0, metavar="N",
                        help="before sending, wait until each topic has N subscribers")
    parser.add_argument("--wait-timeout", type=float, default=5.0, metavar="S",
                        help="deadline for --wait-subscribers, seconds (default 5)")
    parser.add_argument("--live", nargs="?", const=f"{DEFAULT_HOST}:{DEFAULT_PORT}",
                        default=None, metavar="[HOST:]PORT",
                        help="serve the file to Foxglove with its playback controls instead "
                             f"of publishing it (default {DEFAULT_HOST}:{DEFAULT_PORT})")
    parser.add_argument("--once", action="store_true",
                        help="with --live: stop once playback reaches the end")
    args = parser.parse_args(argv)
    if args.rate < 0 or args.wait_subscribers < 0 or args.wait_timeout < 0:
        _fail("--rate, --wait-subscribers and --wait-timeout must be >= 0")
    if args.domain is not None and not 0 <= args.domain <= 232:
        _fail("--domain must be in 0..232")
    if args.fast:
        args.rate = 0.0
    if args.live is not None:
        if args.fast or args.rate == 0 or args.clock or args.wait_subscribers:
            _fail("--live plays at a speed > 0 under Foxglove's controls; it takes no --fast, "
                  "--clock or --wait-subscribers")
        try:
            check_free(*parse_address(args.live))
        except LiveError as err:
            _fail(f"--live: {err}")
    elif args.once:
        _fail("--once goes with --live")
    return args


def _open(args: argparse.Namespace) -> tuple[MessageReader, dict[int, ChannelInfo]]:
    """Open and scan the file; exit 2 if it is unusable or no requested topic is in it."""
    try:
        reader = read_messages(args.log, args.topics)
        channels = reader.scan()
    except ReplayError as err:
        _fail(str(err))
    present = {info.topic for info in channels.values()}
    missing = sorted(set(args.topics or ()) - present)
    if args.topics and not present:
        _fail(f"none of the topics {args.topics} is in {args.log}")
    if missing:
        _warn(f"not in {args.log}: {', '.join(missing)}")
    return reader, channels


def _run(args: argparse.Namespace, reader: MessageReader,
         channels: dict[int, ChannelInfo]) -> dict[str, int]:
    """Create a node and publishers, wait for subscribers, play; return counts per topic."""
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node
    from rclpy.signals import SignalHandlerOptions

    context = Context()
    rclpy.init(context=context, domain_id=args.domain,
               signal_handler_options=SignalHandlerOptions.NO)
    node = Node("mcap_replay", context=context, enable_rosout=False,
                start_parameter_services=False)
    player = _Player(node, channels, args.clock)
    try:
        if args.wait_subscribers > 0:
            short = player.wait_for_subscribers(args.wait_subscribers, args.wait_timeout)
            if short:
                _warn(f"fewer than {args.wait_subscribers} subscribers after "
                      f"{args.wait_timeout:g} s on: {', '.join(short)}")
        play(reader, player, args.rate)
        player.wait_for_acks(2.0)
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)
    return player.counts


def _serve(args: argparse.Namespace) -> int:
    """--live: serve the file to Foxglove until Ctrl-C (or its end, --once)."""
    import signal
    import threading

    from .live import announce
    from .live_playback import serve_recording

    host, port = parse_address(args.live)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stop.set())
    announce(host, port, tool="replay.py")
    try:
        sent = serve_recording(Path(args.log), args.topics, host, port, args.rate, args.once,
                               stop)
    except (OSError, ValueError) as err:  # LiveError is a ValueError
        _fail(str(err))
    print(f"served {sent} messages from {args.log}", flush=True)
    return 0


def main(argv: list[str] | None = None) -> int:
    """Replay the file named on the command line; return the exit code."""
    args = parse_args(argv)
    reader, channels = _open(args)
    if args.live is not None:
        return _serve(args)
    try:
        counts = _run(args, reader, channels)
    except KeyboardInterrupt:
        print("replay.py: interrupted", file=sys.stderr)
        return 130
    except ReplayError as err:
        _fail(str(err))
    if reader.truncated:
        _warn(f"{args.log} is truncated ({reader.damage}); replayed every complete message "
              "before the end")
    per_topic = ", ".join(f"{t}={n}" for t, n in sorted(counts.items())) or "nothing"
    print(f"replayed {sum(counts.values())} messages from {args.log}: {per_topic}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
