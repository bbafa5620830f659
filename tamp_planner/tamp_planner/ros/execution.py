"""The execution side of the episode loop over ROS: poses in, commands out.

`TopicExecution` implements `tamp_planner.episode.Execution` on what the planner node
hears and says: it waits on an `Observer` fed by the pose callbacks until every body is
observed, fresh and at rest, syncs a planning-world state from the poses, and runs an
action by latching it as the node's command (streamed by the node's timer) for dt on
the node clock, then zero for t_rest and until everything rests. A motion-capture fault
mid-action aborts it (the node's stream is zero meanwhile anyway). No rclpy here: the
node hands in its clock, its command latch and its status line.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import numpy as np

from ..config import PlannerConfig
from ..episode import MAX_SETTLE_S, Interrupted, Observation, RestCallback
from ..observer import Observer
from ..world import NU, World

TOOL = "tool"  #: observer name of the gripper pose
FRESH_WAIT_S = 1.0  #: how long (s) an action waits for fresh poses before it is skipped
#: how the status reason of an action cut short by a motion-capture fault begins
ABORTED, SKIPPED = "action aborted:", "action skipped:"
CUT_SHORT = (ABORTED, SKIPPED)
_POLL_S = 0.002


class TopicExecution:
    """Actions as streamed commands, states from motion capture (see the module docstring).

    now(): the node clock (s, sim-time aware); command(u): latch the (NU,) command the
    node streams; finger(): the last finger opening heard (m); say(reason): the status
    line; warn(text): the node's log."""

    realtime = True  #: actions take real time: the next decision is prepared meanwhile

    def __init__(self, world: World, cfg: PlannerConfig, observer: Observer,
                 now: Callable[[], float], command: Callable[[np.ndarray], None],
                 finger: Callable[[], float], say: Callable[[str], None],
                 warn: Callable[[str], None], stop: threading.Event) -> None:
        self.world, self.cfg, self.observer = world, cfg, observer
        self._now, self._command, self._finger = now, command, finger
        self._say, self._warn, self._stop = say, warn, stop
        self._names = [o.name for o in world.scene.objects]
        #: set once an action's command has been streamed (`Execution.streamed`)
        self.streamed = threading.Event()
        #: `Execution.on_rest`, set by the episode loop (None: not called)
        self.on_rest: RestCallback | None = None
        #: what begin() waits for first, before the poses (the node's recorder match;
        #: meanwhile the first decision may be begun from the scene, `Lookahead.anticipate`)
        self.before_begin: Callable[[], None] | None = None

    # --- Execution -------------------------------------------------------------------------
    def begin(self) -> None:
        """Wait for before_begin, if set, then until every body is observed, healthy and
        at rest."""
        if self.before_begin is not None:
            self.before_begin()
        self._wait_ready()

    def observe(self) -> Observation:
        """The planning-world state synced from the latest poses, and the objects' heights."""
        objects = np.array([self.observer.planar(n) for n in self._names])
        gx, gy, gyaw = self.observer.planar(TOOL)
        state = self.world.with_poses(self.world.get_state(), objects=objects,
                                      gripper=[gx, gy, gyaw, self._finger()])
        heights = np.array([self.observer.latest(n).z for n in self._names])
        return Observation(state, heights)

    def execute(self, action: np.ndarray) -> float:
        """Stream the action for dt, then zero for t_rest and until at rest; returns the
        time (s, node clock) it took. With on_rest set, it hears during t_rest when every
        body rests (and when they move again)."""
        start = self._now()
        try:  # (the episode loop clears it before it starts the next preparation)
            self._stream(action, self.cfg.dt)
        finally:
            self.streamed.set()
        if self.on_rest is None:
            self._sleep(self.cfg.t_rest)
        else:
            self._settle_watched(start)
        self._wait_ready(MAX_SETTLE_S)
        return self._now() - start

    def _settle_watched(self, start: float) -> None:
        """Sleep t_rest (node clock), calling on_rest with the observed state and the time
        (s) since `start` whenever every body comes to rest, healthy, and with None when
        they move again."""
        end, resting = self._now() + self.cfg.t_rest, False
        while (now := self._now()) < end:
            self._check()
            rest = self.observer.problem(now) is None and self.observer.at_rest(now)
            if rest != resting:
                self.on_rest(self.observe().state if rest else None, now - start)
                resting = rest
            time.sleep(5 * _POLL_S)

    def final_step(self, action: np.ndarray, seconds: float) -> float:
        """Hold the final step's action (the grasp; arm still), then wait for rest."""
        start = self._now()
        self._say("grasping")
        self._command(np.asarray(action, dtype=float))
        try:
            self._sleep(seconds)
        finally:  # also when the node stops mid-grasp
            self._command(np.zeros(NU))
        self._wait_ready(MAX_SETTLE_S)
        return self._now() - start

    # --- waiting ---------------------------------------------------------------------------
    def _check(self) -> None:
        if self._stop.is_set():
            raise Interrupted("the node is shutting down")

    def _sleep(self, seconds: float) -> None:
        """Sleep on the node clock (sim time aware), in small wall-clock slices."""
        end = self._now() + seconds
        while self._now() < end:
            self._check()
            time.sleep(_POLL_S)

    def _wait_ready(self, settle_s: float | None = None) -> None:
        """Block until every body is observed, healthy and at rest; with settle_s, at most
        that long (node clock) for rest once the poses are healthy, as in-process (an
        object falling off the table never rests: the judge then sees it dropped)."""
        said = None
        deadline = None if settle_s is None else self._now() + settle_s
        while True:
            self._check()
            now = self._now()
            problem = self.observer.problem(now)
            if problem is None and (self.observer.at_rest(now)
                                    or (deadline is not None and now >= deadline)):
                return
            if problem is not None and problem != said:
                self._say(problem)
                said = problem
            time.sleep(5 * _POLL_S)

    def _stream(self, action: np.ndarray, seconds: float) -> None:
        """Latch the action for `seconds` (node clock), then zero; abort on a fault.

        Planning can starve the pose callbacks on a loaded machine while the robot stands
        still, so the stream starts only once the poses are fresh again (FRESH_WAIT_S)."""
        fresh_by = self._now() + FRESH_WAIT_S
        while self.observer.problem(self._now()) and self._now() < fresh_by:
            self._check()
            time.sleep(_POLL_S)
        problem = self.observer.problem(self._now())
        if problem:  # in the status too: the recording check excuses this action
            self._warn(f"{SKIPPED} {problem}")
            self._say(f"{SKIPPED} {problem}")
            return
        self._command(np.asarray(action, dtype=float))
        try:
            end = self._now() + seconds
            while self._now() < end:
                self._check()
                problem = self.observer.problem(self._now())
                if problem:
                    self._warn(f"{ABORTED} {problem}")
                    self._say(f"{ABORTED} {problem}")
                    break
                time.sleep(_POLL_S)
        finally:
            self._command(np.zeros(NU))
