"""The recorder of a run as bringup sees it: the topics it has recorded a message of, why
it stopped, and the wait until it hears the execution node before the planner starts."""

from __future__ import annotations

import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

from .processes import death
from .record import ERROR, HEARD, STOPPING

#: how long (s) the planner waits for the recorder to hear the execution node (discovery
#: takes 0.1 s, now and then 2.5 s)
RECORD_WAIT_S = 15.0


class RecorderWatch:
    """The recorder's process and the topics it has recorded a message of (it says so on
    stdout, `heard TOPIC`)."""

    def __init__(self, proc: subprocess.Popen) -> None:
        self.proc = proc
        self.heard: set[str] = set()
        self.error: str | None = None  #: why it stopped recording early, as it says
        self.stopping = False  #: it was told to stop (and records a last 0.3 s)
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self) -> None:
        for line in self.proc.stdout:  # type: ignore[union-attr]
            if line.startswith(HEARD):
                with self._lock:
                    self.heard.add(line[len(HEARD):].strip())
            elif line.startswith(ERROR):
                self.error = line[len(ERROR):].strip()
            elif line.strip() == STOPPING:
                self.stopping = True

    def death(self) -> str | None:
        """How the recorder ended (or was told to stop, by someone else), or None."""
        ended = death(self.proc)
        return ended or ("stopped by a signal" if self.stopping else None)

    def join(self, timeout_s: float = 2.0) -> None:
        """Wait for the end of the recorder's stdout (it has exited)."""
        self._thread.join(timeout=timeout_s)

    def wait_heard(self, topics: list[str], timeout_s: float,
                   going: Callable[[], bool]) -> list[str]:
        """Wait until the recorder has recorded a message of each topic, for at most
        timeout_s and while going(); return the topics it has not."""
        deadline = time.monotonic() + timeout_s
        while True:
            with self._lock:
                missing = [t for t in topics if t not in self.heard]
            if not missing or time.monotonic() > deadline or not going():
                return missing
            time.sleep(0.02)



def hold_until_recorded(recorder: RecorderWatch, scene_file: Path, going: Callable[[], bool],
                         timeout_s: float = RECORD_WAIT_S) -> None:
    """Start the planner only once the recorder has recorded the execution node's streams,
    so the MCAP holds the cell as it was before the first command. going(): False stops
    the wait (the execution node died, or an interrupt). The planner itself waits for the
    recorder to match its publishers (its await_recorder parameter)."""
    from tamp_planner.ros import interface
    from tamp_planner.scene import load_scene

    topics = [interface.JOINT_STATES, interface.TOOL_POSE] + [
        interface.body_topic(o.name) for o in load_scene(scene_file).objects]
    missing = recorder.wait_heard(topics, timeout_s, going)
    if missing and going():
        print(f"bringup: warning: after {timeout_s:.0f} s the recorder still does not hear "
              f"{', '.join(missing)}; starting the planner anyway", file=sys.stderr)

