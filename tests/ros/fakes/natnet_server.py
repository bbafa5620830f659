"""A fake OptiTrack Motive server speaking NatNet 3.1 in unicast mode (UDP, loopback).

On the command port (1510): NAT_CONNECT is answered with NAT_SERVERINFO (application
"Motive", NatNet 3.1) and makes the sender a unicast subscriber; NAT_KEEPALIVE keeps it
one (dropped after 5 s of silence); NAT_REQUEST_MODELDEF is answered with NAT_MODELDEF
(one rigid-body description per body: name, id, parent, offset, no markers);
NAT_REQUEST gets NAT_RESPONSE 0. Frames (NAT_FRAMEOFDATA) go to every subscriber at
`rate_hz`, each `latency_s` after its capture: frame number, no marker sets or markers,
the rigid bodies (id, position, quaternion x y z w, mean error, tracking-valid flag), no
skeletons, labelled markers, force plates or devices, then the suffix: timecode, the
frame timestamp (s since the server started, at capture), and the high-resolution
mid-exposure, data-received and transmit stamps (ticks of a 10 MHz clock).

Bodies are given in Motive's world frame (y up by default in Motive). `frames` records
(frame number, capture wall time time.time()) for tests to check stamps against. A body
named in `untracked` goes out with its tracking-valid flag off (Motive sees too few of its
markers); `send_every = n` sends only every n-th frame (frames lost on the way: a slow
stream, while Motive's frame numbers and timestamps still count every frame).
"""

from __future__ import annotations

import socket
import struct
import threading
import time

from ._net import HOST, Closing

NAT_CONNECT, NAT_SERVERINFO, NAT_REQUEST, NAT_RESPONSE = 0, 1, 2, 3
NAT_REQUEST_MODELDEF, NAT_MODELDEF, NAT_FRAMEOFDATA, NAT_KEEPALIVE = 4, 5, 7, 10
TICK_HZ = 10_000_000
SUBSCRIBER_TIMEOUT_S = 5.0


def _packet(message_id: int, payload: bytes) -> bytes:
    return struct.pack("<HH", message_id, len(payload)) + payload


class FakeNatNetServer(Closing):
    """Motive on loopback. bodies: name -> (position (m), quaternion (x, y, z, w)) in
    Motive's frame; ids are 1, 2, ... in that order."""

    def __init__(self, bodies: dict[str, tuple[tuple, tuple]], port: int = 1510,
                 rate_hz: float = 120.0, latency_s: float = 0.0) -> None:
        self.lock = threading.Lock()
        self.bodies = dict(bodies)
        self.rate_hz, self.latency_s = rate_hz, latency_s
        self.frames: list[tuple[int, float]] = []
        self.subscribers: dict[tuple[str, int], float] = {}
        self.paused = False  #: True: no frames and no answers (Motive gone)
        #: NAT_CONNECT requests to lose (unanswered; keep-alives still subscribe the
        #: sender, so frames reach it before any server info)
        self.lose_connects = 0
        self.untracked: set[str] = set()  #: bodies sent with the tracking-valid flag off
        self.send_every = 1  #: send every n-th frame only (n > 1: a slow stream)
        self._t0_wall = time.time()
        self._sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._sock.bind((HOST, port))  # no SO_REUSEADDR: a second server must fail loudly
        self._sock.settimeout(0.1)
        self._stop = threading.Event()
        self._threads = [threading.Thread(target=self._commands, daemon=True),
                         threading.Thread(target=self._stream, daemon=True)]
        for thread in self._threads:
            thread.start()

    def close(self) -> None:
        """Stop streaming and close the socket."""
        self._stop.set()
        for thread in self._threads:
            thread.join(timeout=2.0)
        self._sock.close()

    # --- commands -------------------------------------------------------------------------
    def _commands(self) -> None:
        while not self._stop.is_set():
            try:
                data, addr = self._sock.recvfrom(65536)
            except (TimeoutError, OSError):
                continue
            if len(data) < 4 or self.paused:
                continue
            (message_id,) = struct.unpack_from("<H", data)
            self._answer(message_id, addr)

    def _answer(self, message_id: int, addr: tuple[str, int]) -> None:
        if message_id == NAT_CONNECT and self.lose_connects > 0:
            self.lose_connects -= 1
            return
        if message_id in (NAT_CONNECT, NAT_KEEPALIVE):
            with self.lock:
                self.subscribers[addr] = time.monotonic()
        if message_id == NAT_CONNECT:
            self._send(_packet(NAT_SERVERINFO, self._server_info()), addr)
        elif message_id == NAT_REQUEST_MODELDEF:
            self._send(_packet(NAT_MODELDEF, self._model_def()), addr)
        elif message_id == NAT_REQUEST:
            self._send(_packet(NAT_RESPONSE, struct.pack("<i", 0)), addr)

    def _send(self, data: bytes, addr: tuple[str, int]) -> None:
        try:
            self._sock.sendto(data, addr)
        except OSError:
            pass

    @staticmethod
    def _server_info() -> bytes:
        name = b"Motive".ljust(256, b"\0")
        versions = bytes([2, 3, 0, 0]) + bytes([3, 1, 0, 0])  # Motive 2.3, NatNet 3.1
        # NatNet 3: high-resolution clock rate, data port, multicast flag, multicast group
        return name + versions + struct.pack("<QH?4B", TICK_HZ, 1511, False, 239, 255, 42, 99)

    def _model_def(self) -> bytes:
        out = struct.pack("<I", len(self.bodies))
        for body_id, name in enumerate(self.bodies, start=1):
            out += struct.pack("<I", 1) + name.encode() + b"\0"  # dataset type 1: rigid body
            out += struct.pack("<Ii3fI", body_id, -1, 0.0, 0.0, 0.0, 0)  # id, parent, offset
        return out

    # --- frames ---------------------------------------------------------------------------
    def _stream(self) -> None:
        period = 1.0 / self.rate_hz
        start = time.time()
        number = 0
        while not self._stop.is_set():
            number += 1
            capture = start + number * period
            delay = capture + self.latency_s - time.time()
            if delay > 0:
                self._stop.wait(delay)
            elif delay < -0.5:  # far behind: skip ahead
                start, number = time.time() - self.latency_s, 0
                continue
            if self.paused or number % self.send_every:
                continue
            self._broadcast(self._frame(number, capture))
            with self.lock:
                self.frames.append((number, capture))

    def _broadcast(self, packet: bytes) -> None:
        now = time.monotonic()
        with self.lock:
            self.subscribers = {a: t for a, t in self.subscribers.items()
                                if now - t < SUBSCRIBER_TIMEOUT_S}
            targets = list(self.subscribers)
        for addr in targets:
            self._send(packet, addr)

    def _frame(self, number: int, capture_wall: float) -> bytes:
        with self.lock:
            bodies = [(*pose, name not in self.untracked) for name, pose in self.bodies.items()]
        out = struct.pack("<III", number, 0, 0)  # frame, marker sets, unlabeled markers
        out += struct.pack("<I", len(bodies))
        for body_id, (pos, quat, tracked) in enumerate(bodies, start=1):
            out += struct.pack("<I3f4ffH", body_id, *pos, *quat, 0.0002, int(tracked))
        out += struct.pack("<IIII", 0, 0, 0, 0)  # skeletons, labeled markers, plates, devices
        t_capture = capture_wall - self._t0_wall
        ticks = round(t_capture * TICK_HZ)
        transmit = round((time.time() - self._t0_wall) * TICK_HZ)
        received = (ticks + transmit) // 2
        out += struct.pack("<IIdQQQH", 0, 0, t_capture, ticks, received, transmit, 0)
        return _packet(NAT_FRAMEOFDATA, out)
