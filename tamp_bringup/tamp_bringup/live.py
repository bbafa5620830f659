"""The live view: a Foxglove WebSocket server (foxglove-sdk) that shows a run as it happens.

The recorder serves it (`record.py --live HOST:PORT`, which bringup's `--live` starts): each
channel it writes to the MCAP file is advertised with the same topic, schema (`ros2msg`,
the full definition), encoding (`cdr`) and metadata, and each message it writes is sent
with the same bytes and log time. So a Foxglove layout made for a recording opens onto the
live run too. `replay.py RUN.mcap --live` serves a recording the same way, with Foxglove's
playback controls (`live_playback`).

The view is read-only: the server advertises no capability that lets a client publish,
call a service or set a parameter. The SDK refuses such a request with an error status to
the client; :class:`LiveServer` logs each refusal on stderr (``live view: refused ...``).

A slow or stuck client cannot slow the stack: the SDK queues at most `BACKLOG` messages
per client and drops the oldest beyond that; logging a message never waits for a client.

Addresses: ``[HOST:]PORT``, default 127.0.0.1:8765. A host beyond the loopback must be
named, and gets a warning (anyone on that network can watch).
"""

from __future__ import annotations

import ipaddress
import logging
import sys
import threading
import time
from typing import Any

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 8765
BACKLOG = 1024  #: messages queued per client; beyond, the oldest is dropped
CLOSE_DRAIN_S = 0.2  #: s a watched server waits at close for its clients' queues
#: s close() waits for the server to stop: the SDK's stop waits on every client's close
#: handshake, which a client that has stopped reading never completes (measured: 26 s,
#: until that client dropped); beyond this the server is left to the process's exit
CLOSE_TIMEOUT_S = 1.0
#: how the SDK logs the error status it sends a client whose request it refuses
_SENT_ERROR = "Sending error to client "
#: what it logs beside that for the same refusal (not said twice)
_SAID_TWICE = "Received message for unknown channel"


class LiveError(ValueError):
    """A bad live-view address, or a server that cannot start (the port is taken)."""


def parse_address(text: str) -> tuple[str, int]:
    """``[HOST:]PORT`` -> (host, port); the host defaults to the loopback.

    :raises LiveError: on a malformed address or a port outside 1..65535.
    """
    host, _, port_text = text.rpartition(":")
    host = host.strip("[]") or DEFAULT_HOST
    try:
        port = int(port_text)
    except ValueError:
        raise LiveError(f"want [HOST:]PORT, got {text!r}") from None
    if not 0 < port < 65536:
        raise LiveError(f"port {port} is not in 1..65535")
    return host, port


def is_loopback(host: str) -> bool:
    """Whether `host` names this machine only (127.0.0.0/8, ::1, localhost)."""
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def exposure_warning(host: str, port: int) -> str | None:
    """The warning for a server bound beyond the loopback, or None."""
    if is_loopback(host):
        return None
    return (f"the live view on {host}:{port} is reachable beyond this machine: anyone on "
            "that network can watch this run (it is read-only; nobody can command through it)")


def check_free(host: str, port: int) -> None:
    """Raise LiveError unless (host, port) can be bound now (before any node starts)."""
    import socket

    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
        with socket.socket(infos[0][0], socket.SOCK_STREAM) as sock:
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            sock.bind(infos[0][4])
    except OSError as exc:
        raise LiveError(f"cannot serve the live view on {host}:{port}: "
                        f"{exc.strerror or exc}") from None


def url(host: str, port: int) -> str:
    """The address a Foxglove client opens."""
    return f"ws://{host}:{port}"


class _Refusals(logging.Handler):
    """Turns the SDK's log of a refused client request into one warning line on stderr
    (``live view: refused a request of client ADDR: WHY; the view is read-only``), and
    passes its other warnings and errors on."""

    def emit(self, record: logging.LogRecord) -> None:
        text = record.getMessage()
        if text.startswith(_SENT_ERROR):
            client, _, why = text[len(_SENT_ERROR):].partition(": ")
            print(f"live view: refused a request of client {client}: {why}; the view is "
                  "read-only", file=sys.stderr, flush=True)
        elif record.levelno >= logging.WARNING and _SAID_TWICE not in text:
            print(f"live view: {text}", file=sys.stderr, flush=True)


class _Watchers:
    """Counts subscriptions, so that a watched server lets its clients drain at close."""

    def __init__(self) -> None:
        self.count = 0
        self._lock = threading.Lock()

    def on_subscribe(self, client: Any, channel: Any) -> None:
        with self._lock:
            self.count += 1

    def on_unsubscribe(self, client: Any, channel: Any) -> None:
        with self._lock:
            self.count -= 1


def _route_sdk_log() -> None:
    """Send the SDK's log (it reaches Python's `logging` as `foxglove.*`) to `_Refusals`
    only, at DEBUG so that refusals are seen, and not to the root logger."""
    import foxglove

    logger = logging.getLogger("foxglove")
    if not any(isinstance(h, _Refusals) for h in logger.handlers):
        logger.addHandler(_Refusals())
    logger.setLevel(logging.DEBUG)
    logger.propagate = False
    foxglove.set_log_level(logging.DEBUG)


class LiveServer:
    """A read-only Foxglove WebSocket server of its own (its own SDK context).

    :param host: address to bind.
    :param port: TCP port (0: any free one; see :attr:`port`).
    :param name: the server's name, shown by the client.
    :param listener: extra `foxglove.websocket.ServerListener` callbacks (playback), or None.
    :param playback_range: (start, end) log time in ns of a recording served for playback
        (`Capability.PlaybackControl`), or None for a live run.
    :raises LiveError: if the server cannot start (the port is taken, the host unknown).
    """

    def __init__(self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT,
                 name: str = "tamp", listener: Any = None,
                 playback_range: tuple[int, int] | None = None) -> None:
        import foxglove
        from foxglove.websocket import Capability

        _route_sdk_log()
        self._foxglove = foxglove
        self.context = foxglove.Context()
        self.watchers = _Watchers()
        capabilities = [Capability.Time] if playback_range else []
        if playback_range:
            capabilities.append(Capability.PlaybackControl)
        try:
            self.server = foxglove.start_server(
                name=name, host=host, port=port, context=self.context,
                server_listener=listener or self.watchers, capabilities=capabilities,
                playback_time_range=playback_range, message_backlog_size=BACKLOG)
        except Exception as exc:  # the SDK raises its own error type for a failed bind
            raise LiveError(f"cannot serve the live view on {host}:{port}: {exc}") from None
        self.host = host
        self.port = self.server.port
        self._closed = False

    def channel(self, topic: str, schema_name: str, definition: str,
                metadata: dict[str, str]) -> Any:
        """Advertise a ROS 2 topic as the MCAP file holds it: ros2msg schema, CDR."""
        schema = self._foxglove.Schema(name=schema_name, encoding="ros2msg",
                                       data=definition.encode())
        return self._foxglove.Channel(topic, schema=schema, message_encoding="cdr",
                                      context=self.context, metadata=dict(metadata))

    def close(self) -> None:
        """Stop serving; a watched server first gives its clients `CLOSE_DRAIN_S` to take
        what is queued for them. Returns within `CLOSE_TIMEOUT_S` more, whatever a client
        does (a stuck one is left behind, and goes with the process)."""
        if self._closed:
            return
        self._closed = True
        if self.watchers.count > 0:
            time.sleep(CLOSE_DRAIN_S)
        stopping = threading.Thread(target=self.server.stop, daemon=True)
        stopping.start()
        stopping.join(CLOSE_TIMEOUT_S)
        if stopping.is_alive():
            print(f"live view: a client has stopped reading; not waiting for it after "
                  f"{CLOSE_TIMEOUT_S:g} s", file=sys.stderr, flush=True)


def announce(host: str, port: int, tool: str) -> None:
    """Say on stderr where to watch, and warn when that is beyond this machine."""
    warning = exposure_warning(host, port)
    if warning:
        print(f"{tool}: warning: {warning}", file=sys.stderr, flush=True)
    print(f"{tool}: live view on {url(host, port)} (Foxglove: Open connection, then this "
          "address)", file=sys.stderr, flush=True)
