"""The execution world behind the sim bridge, without ROS: limits, watchdog, pacing, poses.

Units: metres, radians, seconds; "sim time" is MuJoCo's `data.time`, "wall time" is
`time.monotonic()`. The node (bridge_node.py) only converts messages and calls these.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from tamp_planner.commands import clamp_planar
from tamp_planner.config import PhysicsConfig
from tamp_planner.reality import Cell, Reality, draw
from tamp_planner.rollout import noise_force_scale, step_world
from tamp_planner.scene import Scene
from tamp_planner.streams import episode_streams
from tamp_planner.world import NU, World

Clock = Callable[[], float]


@dataclass(frozen=True)
class Limits:
    """Command limits: linear speed (m/s), yaw rate (rad/s), finger speed (m/s)."""

    linear: float
    yaw: float
    finger: float


def clamp_twist(vx: float, vy: float, wz: float, limits: Limits
                ) -> tuple[tuple[float, float, float], bool]:
    """Clamp a planar twist to the bridge's limits (see `clamp_planar`)."""
    return clamp_planar(vx, vy, wz, limits.linear, limits.yaw)


def clamp_finger(rate: float, limits: Limits) -> tuple[float, bool]:
    """Clip a finger velocity (m/s) to +-limits.finger; returns it and whether it changed."""
    clipped = min(max(rate, -limits.finger), limits.finger)
    return clipped, clipped != rate


class CommandLatch:
    """The latest twist and finger command with their wall-clock arrival; thread-safe.

    `command()` gives the 4-vector [vx, vy, yaw_rate, finger_rate] with each part zeroed
    once it is older than the watchdog (s), and all zero after `stop()`. latency_s: a
    command acts only this long after it arrived (a cell's command latency); the watchdog
    counts from then.
    """

    def __init__(self, watchdog_s: float, clock: Clock = time.monotonic,
                 latency_s: float = 0.0) -> None:
        self.watchdog_s, self.latency_s = watchdog_s, latency_s
        self._clock = clock
        self._lock = threading.Lock()
        self._twist = (0.0, 0.0, 0.0)
        self._finger = 0.0
        self._t_twist = self._t_finger = -math.inf
        self._stopped = False
        self._queue: deque[tuple[float, str, object]] = deque()  # commands not yet acting

    def set_twist(self, twist: tuple[float, float, float]) -> None:
        """Latch a (clamped, finite) twist (m/s, m/s, rad/s) now."""
        self._push("twist", twist)

    def set_finger(self, rate: float) -> None:
        """Latch a (clamped, finite) finger velocity (m/s) now."""
        self._push("finger", rate)

    def _push(self, kind: str, value: object) -> None:
        with self._lock:
            self._queue.append((self._clock() + self.latency_s, kind, value))

    def _release(self, now: float) -> None:
        """Make the commands whose latency has passed the latest (lock held)."""
        while self._queue and self._queue[0][0] <= now:
            t, kind, value = self._queue.popleft()
            if kind == "twist":
                self._twist, self._t_twist = value, t  # type: ignore[assignment]
            else:
                self._finger, self._t_finger = value, t  # type: ignore[assignment]

    def stop(self) -> None:
        """Zero the command for good (shutdown)."""
        with self._lock:
            self._stopped = True

    def command(self) -> np.ndarray:
        """(NU,) velocity command for the next physics step, after the watchdog."""
        now = self._clock()
        with self._lock:
            self._release(now)
            if self._stopped:
                return np.zeros(NU)
            twist = self._twist if now - self._t_twist <= self.watchdog_s else (0.0, 0.0, 0.0)
            finger = self._finger if now - self._t_finger <= self.watchdog_s else 0.0
        return np.array([*twist, finger])


def workspace_limit(ctrl: np.ndarray, xy: np.ndarray, box: tuple[float, float, float, float],
                    h: float) -> tuple[np.ndarray, bool]:
    """Zero the x or y velocity of ctrl that would take the point xy (m) out of
    box = (xmin, xmax, ymin, ymax) within one step of h (s). Returns (ctrl, limited)."""
    out = np.array(ctrl, dtype=float)
    limited = False
    for axis, (lo, hi) in enumerate((box[:2], box[2:])):
        nxt = xy[axis] + out[axis] * h
        if (nxt > hi and out[axis] > 0.0) or (nxt < lo and out[axis] < 0.0):
            out[axis] = 0.0
            limited = True
    return out, limited


class Pacer:
    """Keeps sim time at wall time x real_time_factor from one anchor, so it never drifts.

    Late by more than max_lag_s (sim s) it gives up that time (re-anchors) and adds it to
    `dropped_s`, rather than running flat out to catch up.
    """

    def __init__(self, real_time_factor: float, h: float, max_lag_s: float = 0.25,
                 clock: Clock = time.monotonic) -> None:
        self.rtf, self.h, self.max_lag_s = real_time_factor, h, max_lag_s
        self._clock = clock
        self._sim0 = 0.0
        self._wall0 = clock()
        self.dropped_s = 0.0  #: sim time given up because the loop fell behind

    def start(self, sim_t: float) -> None:
        """Anchor sim time sim_t (s) to now."""
        self._sim0, self._wall0 = sim_t, self._clock()

    def target(self) -> float:
        """The sim time (s) that should have been reached by now."""
        return self._sim0 + (self._clock() - self._wall0) * self.rtf

    def steps_due(self, sim_t: float) -> int:
        """Physics steps to take now to catch up with wall time."""
        lag = self.target() - sim_t
        if lag > self.max_lag_s:
            self.dropped_s += lag - self.h
            self.start(sim_t + self.h)
            lag = self.h
        return max(0, int(math.floor(lag / self.h + 1e-9)))

    def due_ago_s(self, sim_t: float) -> float:
        """Wall seconds since sim time sim_t (s) was due (0 if not yet: never in the future)."""
        return max(0.0, (self.target() - sim_t) / self.rtf)

    def wait_s(self, sim_t: float) -> float:
        """Wall seconds until the step after sim_t is due (0 if already due)."""
        return max(0.0, (sim_t + self.h - self.target()) / self.rtf)


class Ticker:
    """Fires every period (s) of sim time from t0, on a fixed grid (no drift); if more than
    a period late it skips ahead instead of firing in a burst."""

    def __init__(self, period: float, t0: float = 0.0) -> None:
        self.period = period
        self._next = t0

    def due(self, t: float) -> bool:
        """Whether a tick falls due at sim time t (consumes it)."""
        if t + 1e-9 < self._next:
            return False
        self._next += self.period
        if self._next <= t:
            self._next = t + self.period
        return True


class DelayLine:
    """Items released a fixed delay (s of sim time) after they were pushed."""

    def __init__(self, delay_s: float) -> None:
        self.delay_s = delay_s
        self._queue: deque[tuple[float, object]] = deque()

    def push(self, t: float, item: object) -> None:
        """Queue item captured at sim time t."""
        self._queue.append((t + self.delay_s, item))

    def pop_ready(self, t: float) -> list[object]:
        """The items due by sim time t, oldest first."""
        ready = []
        while self._queue and self._queue[0][0] <= t + 1e-9:
            ready.append(self._queue.popleft()[1])
        return ready


@dataclass(frozen=True)
class Snapshot:
    """What the sensors see at one instant of sim time (s)."""

    time: float
    objects: np.ndarray  #: (D, 3) object [x, y, yaw] (m, m, rad)
    object_z: np.ndarray  #: (D,) object centre heights (m)
    gripper: np.ndarray  #: (4,) gripper [x, y, yaw, finger] (m, m, rad, m)
    gripper_vel: np.ndarray  #: (4,) their velocities (m/s, m/s, rad/s, m/s)


def add_pose_noise(snap: Snapshot, std: float, rng: np.random.Generator,
                   yaw_std: float | None = None) -> Snapshot:
    """The snapshot with N(0, std^2) noise on every object's x, y (m) and N(0, yaw_std^2)
    on its yaw (rad; default yaw_std = std)."""
    yaw_std = std if yaw_std is None else yaw_std
    if std <= 0.0 and yaw_std <= 0.0:
        return snap
    scale = np.array([std, std, yaw_std])
    return replace(snap, objects=snap.objects + scale * rng.standard_normal(snap.objects.shape))


class ExecutionWorld:
    """The stochastic world the commands act on: one MuJoCo world stepped one physics step
    at a time with the velocity noise of slope b, the gripper kept inside the workspace."""

    def __init__(self, scene: Scene, b: float, seed: int, workspace_margin: float,
                 physics: PhysicsConfig, reality: Reality | None = None) -> None:
        """physics: the planner's (the scene task's defaults with the same overrides);
        seed: the episode's, whose execution, sensing and cell streams this world draws
        from; reality: how the cell differs from the planner's model (drawn here, as
        `tamp episode --reality` draws it; default exact)."""
        streams = episode_streams(seed)
        self.cell: Cell = draw(reality or Reality(), scene, physics, b, streams.cell)
        self.world = World(self.cell.scene, self.cell.physics, self.cell.com_offsets)
        self.b = self.cell.b
        self.rng = streams.execution
        self.pose_rng = streams.sensing  #: for pose noise, apart from physics
        self._scale = noise_force_scale(self.world)
        xmin, xmax, ymin, ymax = scene.table.bounds()
        m = workspace_margin
        self.box = (xmin - m, xmax + m, ymin - m, ymax + m)
        self.h = self.cell.physics.timestep
        self.gripper_z = float(self.world.data.xpos[self.world.model.body("gripper").id][2])
        self.workspace_stops = 0  #: steps in which the workspace limit zeroed an axis

    @property
    def time(self) -> float:
        """Sim time (s)."""
        return float(self.world.data.time)

    def step(self, ctrl: np.ndarray) -> None:
        """One physics step with command ctrl (NU,), limited to the workspace."""
        d, ix = self.world.data, self.world.index
        ctrl, limited = workspace_limit(ctrl, d.qpos[ix.grip_qpos[:2]], self.box, self.h)
        self.workspace_stops += limited
        step_world(self.world, ctrl, self.b, self.rng, 1, self._scale)

    def zero(self) -> None:
        """Command zero velocity."""
        self.world.data.ctrl[:] = 0.0

    def snapshot(self) -> Snapshot:
        """The current poses and gripper velocities."""
        state = self.world.get_state()
        w = self.world
        return Snapshot(time=self.time, objects=w.object_poses(state),
                        object_z=w.object_positions(state)[:, 2], gripper=w.gripper_pose(state),
                        gripper_vel=np.array(w.data.qvel[w.index.grip_dof]))
