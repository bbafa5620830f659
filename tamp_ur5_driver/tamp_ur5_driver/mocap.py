"""OptiTrack rigid bodies through the `natnet` client in unicast mode (no ROS here).

The client asks Motive for its model definitions (rigid body names by id) and receives
every frame; each tracked rigid body comes out by its Motive name as a pose in the table
frame, stamped with the frame's capture time in wall-clock seconds: Motive's frame
timestamp mapped to wall time by a CaptureClock, with Motive's own processing latency
(transmit minus mid-exposure, in its high-resolution clock) taken off the arrival time.
No frame for `timeout` seconds means the stream is lost: report, reconnect with back-off.
"""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from natnet import DataDescriptions, DataFrame, NatNetClient, NatNetError
from natnet.data_frame import FrameSuffix

from .calibration import MocapCalibration
from .geometry import Transform
from .runtime import ERROR, OK, WARN, Backoff, CaptureClock, Health

CONNECT_TIMEOUT_S = 2.0
MODELDEF_RETRY_S = 1.0  #: re-ask for model definitions while names are missing


@dataclass(frozen=True)
class BodyPose:
    """A rigid body in the table frame."""

    name: str  #: Motive's name of the body
    position: tuple[float, float, float]  #: m
    quat: tuple[float, float, float, float]  #: (x, y, z, w)
    stamp: float  #: wall-clock capture time (s)


def local_address_for(server: str) -> str:
    """This machine's address on the route to server (a UDP connect sends nothing)."""
    probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        probe.connect((server, 1))
        return probe.getsockname()[0]
    except OSError:
        return "127.0.0.1"
    finally:
        probe.close()


def natnet_client(server: str, cal: MocapCalibration, local: str = "") -> NatNetClient:
    """A unicast NatNet client for Motive at server (not connected yet); local: this
    machine's address towards it ("": the calibration's, or the one on the route)."""
    return NatNetClient(server_ip_address=server,
                        local_ip_address=local or cal.local_address or local_address_for(server),
                        command_port=cal.command_port, use_multicast=False)


class TickRate:
    """Motive's high-resolution clock rate (ticks/s), from mid-exposure ticks against frame
    timestamps over the longest baseline seen."""

    def __init__(self) -> None:
        self.first: tuple[float, int] | None = None
        self.hz: float | None = None

    def update(self, timestamp: float, ticks: int) -> float | None:
        """Feed one frame; the rate once two frames a little apart were seen."""
        if not ticks:
            return self.hz
        if self.first is None or timestamp < self.first[0]:
            self.first = (timestamp, ticks)
        elif timestamp - self.first[0] > 1e-3 and ticks > self.first[1]:
            self.hz = (ticks - self.first[1]) / (timestamp - self.first[0])
        return self.hz


def motive_latency(suffix: FrameSuffix, ticks: TickRate) -> float | None:
    """Motive's own latency of a frame (s): transmit minus mid-exposure in its
    high-resolution clock (NatNet 3 and later; `ticks` learns the clock's rate); None
    where the frame does not give it."""
    hz = ticks.update(suffix.timestamp, suffix.stamp_camera_mid_exposure or 0)
    if hz and suffix.stamp_transmit and suffix.stamp_transmit >= suffix.stamp_camera_mid_exposure:
        return (suffix.stamp_transmit - suffix.stamp_camera_mid_exposure) / hz
    return None


class MocapStream:
    """Owns the NatNet client; `run` keeps it connected until stop is set."""

    def __init__(self, server: str, cal: MocapCalibration, table_from_mocap: Transform,
                 on_body: Callable[[BodyPose], None], health: Health,
                 on_health: Callable[[], None]) -> None:
        self.server, self.cal, self.table_from_mocap = server, cal, table_from_mocap
        self.on_body, self.health, self.on_health = on_body, health, on_health
        self.local = cal.local_address or local_address_for(server)
        self.names: dict[int, str] = {}
        self.frames = 0
        self._last_frame = -float("inf")  #: monotonic arrival of the latest frame
        self._clock = CaptureClock()
        self._ticks = TickRate()
        self._lock = threading.Lock()

    # --- callbacks (NatNet's threads) -----------------------------------------------------
    def _on_descriptions(self, desc: DataDescriptions) -> None:
        with self._lock:
            self.names = {rb.id_num: rb.name for rb in desc.rigid_bodies}

    def _on_frame(self, frame: DataFrame) -> None:
        arrival = time.time()
        with self._lock:
            self._last_frame = time.monotonic()
            self.frames += 1
            names = dict(self.names)
            stamp = self._stamp(frame, arrival)
        for body in frame.rigid_bodies or ():
            name = names.get(body.id_num)
            if name is None or body.tracking_valid is False:
                continue
            if self.cal.bodies and name not in self.cal.bodies:
                continue
            pose = self.table_from_mocap @ Transform.from_quat(body.pos, body.rot)
            self.on_body(BodyPose(name, tuple(pose.translation.tolist()), pose.quat(), stamp))

    def _stamp(self, frame: DataFrame, arrival: float) -> float:
        latency = motive_latency(frame.suffix, self._ticks) or 0.0
        return self._clock.stamp(frame.suffix.timestamp, arrival, latency)

    # --- the connection ------------------------------------------------------------------
    def run(self, stop: threading.Event) -> None:
        """Connect, watch the frames, reconnect with back-off when they stop."""
        backoff = Backoff()
        while not stop.is_set():
            with self._lock:
                self.names = {}  # Motive may have changed its assets meanwhile
            client = natnet_client(self.server, self.cal, self.local)
            client.on_data_description_received_event.handlers.append(self._on_descriptions)
            client.on_data_frame_received_event.handlers.append(self._on_frame)
            try:
                self._report(WARN, f"connecting to Motive at {self.server}:"
                                   f"{self.cal.command_port}")
                client.connect(timeout=CONNECT_TIMEOUT_S)
                client.run_async()
                self._watch(client, stop, backoff)
                problem = f"no frame for {self.cal.timeout} s"
            except (TimeoutError, OSError, NatNetError) as exc:
                problem = f"no answer ({type(exc).__name__}: {exc})"
            except (TypeError, ValueError, IndexError) as exc:
                # natnet's client parses a frame that comes before Motive's server info
                # without a protocol version, and raises TypeError out of connect(). It
                # happens when Motive answers the keep-alives but its answer to the connect
                # was lost (Motive came back while the driver reconnected): it ended the
                # mocap thread for good. A fresh connect gets the server info.
                problem = f"a packet before Motive's server info ({type(exc).__name__}: {exc})"
            finally:
                client.shutdown()
            if not stop.is_set():
                delay = backoff.next_delay()
                self._report(ERROR, f"motion capture lost: {problem}; retry in {delay:.2f} s")
                stop.wait(delay)

    def _watch(self, client: NatNetClient, stop: threading.Event, backoff: Backoff) -> None:
        """Return when frames stop coming (or stop is set); ask for names meanwhile."""
        started = time.monotonic()
        last_ask = -float("inf")
        while not stop.wait(0.05):
            now = time.monotonic()
            with self._lock:
                last, names = self._last_frame, dict(self.names)
            if now - max(last, started) > self.cal.timeout:
                return
            if not names and now - last_ask > MODELDEF_RETRY_S:
                client.request_modeldef()
                last_ask = now
            if last > started:
                backoff.reset()
                self._report(OK if names else WARN, "streaming" if names else
                             "streaming, waiting for Motive's model definitions",
                             bodies=",".join(sorted(names.values())), frames=self.frames)

    def _report(self, level: int, message: str, **values: object) -> None:
        if self.health.set(level, message, **values):
            self.on_health()
