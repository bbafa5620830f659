"""A recording served to Foxglove with its playback controls: `replay.py RUN.mcap --live`.

The file's messages are read into memory (a run is a few MB) with their channels as stored
(topic, encoding, schema, metadata), and served by a read-only `live.LiveServer` that
advertises `PlaybackControl`: Foxglove shows the recording's time range, and its play,
pause, seek and speed controls drive :class:`Playback`. Each message goes out with its
recorded bytes and log time, at its recorded spacing divided by the playback speed.
Nothing is published on a ROS graph.
"""

from __future__ import annotations

import bisect
import sys
import threading
import time
from pathlib import Path
from typing import Any

from tamp_planner.recording import RecordedMessage, Recording

from .live import LiveServer

TICK_S = 0.05  #: s the player sleeps at most between looks at its state
MIN_SPEED, MAX_SPEED = 0.01, 100.0


def load(path: Path, topics: list[str] | None) -> tuple[Recording, list[RecordedMessage]]:
    """The recording and its messages (of `topics`; None: all) sorted by log time."""
    recording = Recording(path)
    messages = sorted(recording.raw(topics), key=lambda m: m.log_time_ns)
    return recording, messages


class Playback:
    """Plays `messages` onto a LiveServer's channels under Foxglove's playback controls.

    :param recording: the file (its channels as stored).
    :param messages: its messages, sorted by log time.
    :param speed: the starting playback speed (1 = as recorded).
    """

    def __init__(self, recording: Recording, messages: list[RecordedMessage],
                 speed: float = 1.0) -> None:
        from foxglove.websocket import PlaybackStatus

        if not messages:
            raise ValueError(f"{recording.path} holds no message to play")
        self._status_enum = PlaybackStatus
        self.messages = messages
        self.times = [m.log_time_ns for m in messages]
        self.speed = min(max(speed, MIN_SPEED), MAX_SPEED)
        self.status = PlaybackStatus.Paused
        self.index = 0
        self.current = self.times[0]
        self._anchor: tuple[float, int] | None = None  # (wall s, log ns) while playing
        self._lock = threading.Lock()
        self._recording = recording
        self.channels: dict[int, Any] = {}
        self.sent = 0
        self.server: LiveServer | None = None

    @property
    def time_range(self) -> tuple[int, int]:
        """First and last log time (ns)."""
        return self.times[0], self.times[-1]

    def serve(self, host: str, port: int, name: str) -> LiveServer:
        """Start the server and advertise the recording's channels."""
        self.server = LiveServer(host, port, name=name, listener=self,
                                 playback_range=self.time_range)
        for cid in sorted({m.channel_id for m in self.messages}):
            channel, schema = self._recording.stored_channel(cid)
            definition = schema.data.decode() if schema is not None else ""
            self.channels[cid] = self.server.channel(
                channel.topic, schema.name if schema is not None else "", definition,
                dict(channel.metadata))
        return self.server

    # -- the ServerListener callbacks ---------------------------------------------------------
    def on_subscribe(self, client: Any, channel: Any) -> None:
        """Nothing to do: the SDK sends a subscribed client what is logged from then on."""

    def on_unsubscribe(self, client: Any, channel: Any) -> None:
        """Nothing to do."""

    def on_playback_control_request(self, request: Any) -> Any:
        """Apply a play, pause, seek or speed request; answer with the new state."""
        from foxglove.websocket import PlaybackCommand

        with self._lock:
            did_seek = request.seek_time is not None
            if did_seek:
                self._seek(int(request.seek_time))
            self.speed = min(max(float(request.playback_speed or 1.0), MIN_SPEED), MAX_SPEED)
            self._anchor = None
            if request.playback_command == PlaybackCommand.Play:
                if self.index >= len(self.messages):
                    self._seek(self.times[0])
                    did_seek = True
                self.status = self._status_enum.Playing
            elif request.playback_command == PlaybackCommand.Pause:
                self.status = self._status_enum.Paused
            return self._state(did_seek, request.request_id)

    def _seek(self, t_ns: int) -> None:
        """Move to the first message at or after t_ns (lock held)."""
        t_ns = min(max(t_ns, self.times[0]), self.times[-1])
        self.index = bisect.bisect_left(self.times, t_ns)
        self.current = t_ns
        if self.status == self._status_enum.Ended:
            self.status = self._status_enum.Paused

    def _state(self, did_seek: bool = False, request_id: str | None = None) -> Any:
        from foxglove.websocket import PlaybackState

        return PlaybackState(status=self.status, current_time=self.current,
                             playback_speed=self.speed, did_seek=did_seek,
                             request_id=request_id)

    # -- playing ----------------------------------------------------------------------------
    def step(self) -> float:
        """Send what is due now; return how long (s) to sleep before the next look."""
        with self._lock:
            if self.status != self._status_enum.Playing:
                return TICK_S
            now = time.monotonic()
            if self._anchor is None:
                self._anchor = (now, self.current)
            wall0, log0 = self._anchor
            due_log = log0 + int((now - wall0) * self.speed * 1e9)
            while self.index < len(self.messages) and self.times[self.index] <= due_log:
                m = self.messages[self.index]
                self.channels[m.channel_id].log(m.data, log_time=m.log_time_ns)
                self.index += 1
                self.sent += 1
            self.current = min(due_log, self.times[-1])
            if self.server is not None:
                self.server.server.broadcast_time(self.current)
            if self.index >= len(self.messages):
                self.status = self._status_enum.Ended
                if self.server is not None:
                    self.server.server.broadcast_playback_state(self._state())
                return TICK_S
            wait = (self.times[self.index] - due_log) / 1e9 / self.speed
            return min(max(wait, 0.0), TICK_S)

    @property
    def ended(self) -> bool:
        """Whether playback has reached the end of the recording."""
        return self.status == self._status_enum.Ended


def serve_recording(path: Path, topics: list[str] | None, host: str, port: int,
                    speed: float, once: bool, stop: threading.Event) -> int:
    """Serve a recording until `stop` is set (or, with `once`, until it has played to its
    end); return the number of messages sent."""
    recording, messages = load(path, topics)
    playback = Playback(recording, messages, speed)
    server = playback.serve(host, port, name=f"tamp replay {path.name}")
    print(f"replay.py: serving {len(messages)} messages of {path} "
          f"({(playback.time_range[1] - playback.time_range[0]) / 1e9:.1f} s) to Foxglove; "
          "press play there, Ctrl-C here to stop", file=sys.stderr, flush=True)
    try:
        while not stop.is_set() and not (once and playback.ended):
            time.sleep(playback.step())
    finally:
        server.close()
    return playback.sent
