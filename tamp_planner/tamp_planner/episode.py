"""The closed-loop episode: one loop for every side, in-process or over ROS.

`run_loop` observes, judges, decides, executes and repeats, with a planner (the policy)
and an `Execution` (where actions run and states come from) behind small interfaces.
In-process the execution is `Executor`, a separate stochastic MuJoCo world; over ROS it
is the topics (`tamp_planner.ros.execution`): poses in, commands out. Both give the same
rules and the same `EpisodeResult`.

The rules (Sec. 8.1): success = the task's target in place (push: inside the goal circle;
clutter: held by the closed fingers after the scripted grasp) with every object at rest,
within the time limit; "dropped" = an object's centre left the table top or it fell;
the task's final failure ("grasp_missed") = its final step did not hold; "timeout" =
planning plus execution time reached the limit (180 s) first. A goal reached after the
limit is a timeout. Planning counts on the limit's clock (`tamp_planner.workclock`): the
robot's wall-clock waits (the default; over ROS always), or the decisions' physics steps
at a reference rate, which load cannot change.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Protocol

import numpy as np

from .config import TIME_LIMIT_S, PlannerConfig
from .lookahead import Lookahead
from .planners import Decision, Planner
from .reality import Cell, Reality, draw
from .remote import make_policy
from .rollout import Rollouts, per_step
from .scene import Scene
from .streams import episode_streams
from .task import Task, config_of
from .workclock import WALL, WORK, check, work_wait
from .world import NU, World

REST_SPEED = 0.01  #: m/s; below this an object counts as at rest. chosen.
MAX_SETTLE_S = 1.0  #: extra settling allowed after t_rest before deciding anyway (s). chosen.
FALL_DEPTH = 0.02  #: an object this far (m) below its resting height has fallen. chosen.
#: `Execution.on_rest`: (the observed resting state (nstate,) or None, s since the action began)
RestCallback = Callable[[np.ndarray | None, float], None]


def legacy(record: dict) -> dict:
    """A record with the names of today: `task` (the generator's name, before it was
    `scenario`) becomes `scenario`. Committed results keep the old key."""
    if "task" in record and "scenario" not in record:
        record = {("scenario" if k == "task" else k): v for k, v in record.items()}
    return record


@dataclass
class EpisodeResult:
    """The record of one episode, in-process or over ROS (`tamp episode --json`,
    `bringup.py --json`). Times in s, speeds in m/s; total = planning + execution.
    `scenario` is the scene generator's name (push-high, ...); the scene's task family is
    its scene's `task`."""

    scenario: str
    planner: str
    uncertainty_b: float
    seed: int
    success: bool
    failure: str | None
    n_actions: int
    action_speeds: list[float]
    total_time_s: float
    planning_time_s: float
    execution_time_s: float
    #: per decision: the time (s) the robot waited for it (their sum is planning_time_s)
    decision_times_s: list[float] = field(default_factory=list)
    final_goal_distance_m: float = 0.0
    scene: str = ""
    dropped_objects: list[str] = field(default_factory=list)  #: names, when failure is dropped
    reality: str = "exact"  #: the execution world's reality (`tamp_planner.reality`)
    #: all planning work (s), also what was hidden behind execution (`tamp_planner.lookahead`)
    planning_compute_s: float = 0.0
    #: per decision: its planning work (s), its physics steps, its repair (kept,
    #: re-evaluated, re-planned; first; scratch with the pipeline off) and the prediction
    #: error (m) that chose the repair (None where nothing was predicted)
    decision_compute_s: list[float] = field(default_factory=list)
    decision_steps: list[int] = field(default_factory=list)
    repairs: list[str] = field(default_factory=list)
    prediction_errors_m: list[float | None] = field(default_factory=list)
    #: per decision: the share of the chosen candidate's samples that left the safe zone,
    #: as the chance constraint judged it (`TAMPC.screen`; None for MPC)
    unsafe_shares: list[float | None] = field(default_factory=list)
    #: per action, on the observation its decision was made from (before it ran;
    #: `action_geometry`): the target's remaining distance from done (m,
    #: `Task.goal_distance`: push, to the goal circle; clutter, d_T to the hand point) and
    #: its margins (m) to the table's edge along the action's planar direction and
    #: sideways of it (the nearer side; None for a zero-velocity action)
    action_goal_distances_m: list[float] = field(default_factory=list)
    action_edge_margins_m: list[float | None] = field(default_factory=list)
    action_side_margins_m: list[float | None] = field(default_factory=list)
    #: the accuracy the task demands at its end (m, `Task.goal_size`: push, the goal's
    #: radius; clutter, the hand's tolerance on d_T); None in records older than it
    goal_size_m: float | None = None
    #: the time limit (s; None in records older than it) and the clock it read
    #: (`tamp_planner.workclock`): "wall", the robot's waits as measured (every record older
    #: than the field), or "work", each decision's physics steps at work_rate_steps_per_s
    time_limit_s: float | None = None
    time_limit_clock: str = WALL
    #: the work clock's rate (physics steps/s), where one was known (on either clock)
    work_rate_steps_per_s: float | None = None
    #: on the work clock: planning plus execution (s), and per decision its wait (s)
    #: (`workclock.work_wait`); None and [] without a rate
    work_total_s: float | None = None
    decision_work_s: list[float] = field(default_factory=list)
    #: per decision, when (s since the action before it began) the observation it was
    #: repaired from came at rest (`lookahead_at_rest`); None at t_rest's end or the first
    decision_rest_s: list[float | None] = field(default_factory=list)
    #: per decision, the physics steps of it simulated during the action before it (the
    #: preparation's; 0 for a decision from scratch): with decision_steps and
    #: decision_rest_s, its work-clock wait at any rate (`workclock.work_wait`)
    decision_prepared_steps: list[int] = field(default_factory=list)
    #: per action, the time (s) it took, its settling included (the final step's not)
    action_execution_s: list[float] = field(default_factory=list)

    def to_dict(self) -> dict:
        """Plain dict for JSON."""
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> EpisodeResult:
        """The record of `to_dict` (unknown keys are an error); a record written while the
        generator's name was called `task` is read too (`legacy`)."""
        return cls(**legacy(d))


@dataclass(frozen=True)
class Observation:
    """What the execution side shows the planner: a planning-world state (nstate,) at rest
    synced from the observations, and the objects' observed centre heights (D,) (m; None
    where the state's own heights are the observation)."""

    state: np.ndarray
    heights: np.ndarray | None = None


class Execution(Protocol):
    """The execution side of an episode."""

    def begin(self) -> None:
        """Wait until the episode can start (over ROS: every body observed and at rest)."""

    def observe(self) -> Observation:
        """The current (resting) observation."""

    #: True where actions take real time, during which the planner may work (over ROS);
    #: False where the execution is itself simulated in this process
    realtime: bool
    #: over real time: set once an action's command has been streamed (the preparation of
    #: the next decision waits for it); None in-process
    streamed: threading.Event | None
    #: set by the episode loop where the planner repairs at rest (`lookahead_at_rest`):
    #: during an action's settling, called with the observed state (nstate,) and the time
    #: (s) since the action began once every object rests before t_rest is over, and with
    #: (None, s) where they move again before it is (`Lookahead.rested`); None: not called
    on_rest: RestCallback | None

    def execute(self, action: np.ndarray) -> float:
        """Run one action (NU,) for dt, then let things settle; returns the time (s)."""

    def final_step(self, action: np.ndarray, seconds: float) -> float:
        """Hold action (NU,) for `seconds` with the arm still (the grasp; over ROS then
        wait for rest, at most MAX_SETTLE_S); returns the time (s)."""


class Interrupted(Exception):
    """The execution side was stopped before the episode ended (a node shutting down)."""


def dropped_objects(world: World, state: np.ndarray,
                    heights: np.ndarray | None = None) -> list[str]:
    """Names of the objects whose centre is off the table top or that fell below their
    rest height. heights: (D,) the objects' centre heights (m) where they are observed
    apart from the state (motion capture); None takes them from the state."""
    pos = world.object_positions(state)
    off = world.scene.table.distance_outside(pos[:, :2]) > 0
    fell = (pos[:, 2] if heights is None else np.asarray(heights)) < world.rest_z - FALL_DEPTH
    return [n for n, bad in zip(world.object_names, off | fell, strict=True) if bad]


def action_geometry(world: World, state: np.ndarray, action: np.ndarray
                    ) -> tuple[float, float | None, float | None]:
    """What the task demands of an action (NU,) decided on state (nstate,): the target's
    remaining distance from done (m, `Task.goal_distance`) and its margins (m): how far its
    centre can go along the action's planar velocity before it leaves the table top, and
    sideways of it, to the nearer side (`Table.exit_distance`; the table, not the safe zone,
    so that they stay defined in the safe margin; None for a zero-velocity action).
    Clutter: the target's too (not the obstacles'): the hand pushes it along its own
    direction once it touches it."""
    distance = world.task.goal_distance(world, state)
    velocity = np.asarray(action[:2], dtype=float)
    if np.linalg.norm(velocity) < 1e-9:
        return distance, None, None
    table = world.scene.table
    xy = world.object_positions(state)[world.target_index, :2]
    normal = np.array([-velocity[1], velocity[0]])
    side = min(table.exit_distance(xy, normal), table.exit_distance(xy, -normal))
    return distance, table.exit_distance(xy, velocity), side


def at_rest(world: World, state: np.ndarray) -> bool:
    """All objects slower than REST_SPEED."""
    return bool(np.all(world.object_speeds(state) < REST_SPEED))


def rest_from(world: World, states: np.ndarray) -> int | None:
    """The first index of states (T, nstate) from which every state is `at_rest`; None
    where the last is not."""
    for i in range(len(states) - 1, -1, -1):  # back from the end, to the last motion
        if not at_rest(world, states[i]):
            return None if i == len(states) - 1 else i + 1
    return 0 if len(states) else None


def ready(world: World, state: np.ndarray) -> bool:
    """The task's target is in place (done, or ready for its final step), all at rest."""
    return world.task.in_place(world, state) and at_rest(world, state)


def judge(world: World, obs: Observation) -> str | None:
    """After an action: 'dropped', 'ready' (see `ready`) or None (carry on)."""
    if dropped_objects(world, obs.state, obs.heights):
        return "dropped"
    return "ready" if ready(world, obs.state) else None


def final_verdict(world: World, obs: Observation) -> str:
    """The outcome once ready (after the final step, if the task has one): 'success',
    'dropped' or the task's final failure ('grasp_missed')."""
    if dropped_objects(world, obs.state, obs.heights):
        return "dropped"
    task = world.task
    return "success" if task.holds(world, obs.state) else task.final_failure


@dataclass
class Progress:
    """The running totals of an episode (s). clock: the clock its time limit reads
    (`clocked_s`); rate: the work clock's steps/s (None: no work totals, wall clock only)."""

    clock: str = WALL
    rate: float | None = None

    speeds: list[float] = field(default_factory=list)
    decisions: list[float] = field(default_factory=list)  #: the waits (s)
    compute: list[float] = field(default_factory=list)
    steps: list[int] = field(default_factory=list)
    repairs: list[str] = field(default_factory=list)
    errors: list[float | None] = field(default_factory=list)
    shares: list[float | None] = field(default_factory=list)
    distances: list[float] = field(default_factory=list)  #: per action (m)
    margins: list[float | None] = field(default_factory=list)  #: per action, along (m)
    sides: list[float | None] = field(default_factory=list)  #: per action, sideways (m)
    planning_s: float = 0.0
    execution_s: float = 0.0
    work: list[float] = field(default_factory=list)  #: the waits on the work clock (s)
    rests: list[float | None] = field(default_factory=list)  #: `EpisodeResult.decision_rest_s`
    prepared: list[int] = field(default_factory=list)  #: `.decision_prepared_steps`
    executions: list[float] = field(default_factory=list)  #: `.action_execution_s`
    work_planning_s: float = 0.0

    def __post_init__(self) -> None:
        check(self.clock, self.rate)

    def add(self, decision: Decision, execution_s: float | None = None) -> None:
        """Count a decision annotated by `tamp_planner.lookahead`, made after an action of
        execution_s (s; None for the first)."""
        info = decision.info
        if self.rate is not None:
            wait = work_wait(info["steps"], info.get("prepared_steps", 0), execution_s or 0.0,
                             self.rate, info.get("rest_s"))
            self.work.append(wait)
            self.work_planning_s += wait
        self.planning_s += info["wait_s"]
        self.decisions.append(info["wait_s"])
        self.compute.append(info["compute_s"])
        self.steps.append(info["steps"])
        self.repairs.append(info["repair"])
        self.rests.append(info.get("rest_s"))
        self.prepared.append(int(info.get("prepared_steps", 0)))
        error = info["prediction_error_m"]
        self.errors.append(None if error is None else round(error, 5))
        share = info.get("unsafe_share")
        self.shares.append(None if share is None else round(share, 4))

    def measure(self, world: World, state: np.ndarray, action: np.ndarray) -> None:
        """Count the task's demand when `action` is decided on `state` (`action_geometry`)."""
        distance, along, side = action_geometry(world, state, action)
        self.distances.append(round(distance, 5))
        self.margins.append(None if along is None else round(along, 5))
        self.sides.append(None if side is None else round(side, 5))

    @property
    def total_s(self) -> float:
        """Planning plus execution (s)."""
        return self.planning_s + self.execution_s

    @property
    def work_total_s(self) -> float | None:
        """Planning on the work clock plus execution (s); None without a rate."""
        return None if self.rate is None else self.work_planning_s + self.execution_s

    @property
    def clocked_s(self) -> float:
        """What the time limit is judged on (s): `total_s` on the wall clock, `work_total_s`
        on the work clock."""
        return self.work_planning_s + self.execution_s if self.clock == WORK else self.total_s


@dataclass(frozen=True)
class Names:
    """What names an episode in its record."""

    scenario: str  #: the generator (push-low, ...), else the scene's task family
    planner: str
    uncertainty_b: float
    seed: int
    scene: str
    reality: str = "exact"

    @classmethod
    def of(cls, scene: Scene, planner: str, b: float, seed: int, reality: str = "exact"
           ) -> Names:
        """The names of an episode of `scene`."""
        return cls(str(scene.meta.get("generator", scene.task)), planner, float(b), seed,
                   scene.name, reality)


def _step(task: Task, world: World, cfg: PlannerConfig, execution: Execution,
          obs: Observation, progress: Progress, time_limit_s: float
          ) -> tuple[str | None, Observation]:
    """Judge an observation; on 'ready' run the task's final step and judge again.
    Returns (outcome or None to carry on, the last observation)."""
    verdict = judge(world, obs)
    if verdict != "dropped" and progress.clocked_s >= time_limit_s:
        return "timeout", obs  # success counts only within the limit (Sec. 8.1)
    if verdict != "ready":
        return verdict, obs
    final = task.final_step(world, cfg)
    if final is not None:
        progress.execution_s += execution.final_step(*final)
        obs = execution.observe()
    verdict = final_verdict(world, obs)
    if verdict != "dropped" and progress.clocked_s >= time_limit_s:
        return "timeout", obs  # the grasp too must end within the limit
    return verdict, obs


def run_loop(world: World, policy: Planner, execution: Execution, cfg: PlannerConfig,
             names: Names, time_limit_s: float = TIME_LIMIT_S,
             on_decision: Callable[[Decision, Observation, Progress], None] | None = None,
             on_action: Callable[[int, Decision, np.ndarray], None] | None = None,
             time_limit_clock: str = WALL, work_rate: float | None = None,
             ) -> EpisodeResult:
    """The episode: observe, judge, decide, execute, until an outcome. Each next decision
    is prepared during the action before it and repaired on arrival (`Lookahead`).

    world: the planner's world (judging uses its geometry); on_decision(decision, obs,
    progress) runs after each decision, before its execution; on_action(i, decision,
    state_after) after each executed action. time_limit_clock: the clock the limit reads,
    "wall" or "work" (`tamp_planner.workclock`); work_rate: the work clock's physics steps/s
    (needed for "work"; with "wall", only the record's work totals). Raises Interrupted if
    the execution stops, ValueError for a bad clock or rate.
    """
    task = world.task
    progress = Progress(clock=time_limit_clock, rate=work_rate)
    with Lookahead.of(policy, execution.realtime) as pipeline:
        pipeline.anticipate(world.get_state())  # the scene as its file gives it
        execution.begin()
        obs = execution.observe()
        executed_s: float | None = None  # the last action's time (s); None before the first
        if pipeline.enabled and pipeline.at_rest:
            execution.on_rest = pipeline.rested
        while True:
            outcome, obs = _step(task, world, cfg, execution, obs, progress, time_limit_s)
            if outcome is not None:
                break
            decision = (pipeline.first(obs.state) if executed_s is None
                        else pipeline.finish(obs.state, executed_s))
            progress.add(decision, executed_s)
            progress.measure(world, obs.state, decision.action)
            if on_decision is not None:
                on_decision(decision, obs, progress)
            if execution.streamed is not None:
                execution.streamed.clear()
            pipeline.start(obs.state, decision.action, execution.streamed,
                           decision.samples[decision.chosen] if len(decision.samples) else None)
            executed_s = execution.execute(decision.action)
            progress.execution_s += executed_s
            progress.executions.append(round(executed_s, 4))
            progress.speeds.append(decision.speed)
            obs = execution.observe()
            if on_action is not None:
                on_action(len(progress.speeds), decision, obs.state)
    return EpisodeResult(
        scenario=names.scenario, planner=names.planner, uncertainty_b=names.uncertainty_b,
        seed=names.seed, success=outcome == "success",
        failure=None if outcome == "success" else outcome, n_actions=len(progress.speeds),
        action_speeds=[round(s, 4) for s in progress.speeds], total_time_s=progress.total_s,
        planning_time_s=progress.planning_s, execution_time_s=progress.execution_s,
        decision_times_s=progress.decisions,
        final_goal_distance_m=task.goal_distance(world, obs.state), scene=names.scene,
        dropped_objects=dropped_objects(world, obs.state, obs.heights), reality=names.reality,
        planning_compute_s=float(sum(progress.compute)), decision_compute_s=progress.compute,
        decision_steps=progress.steps, repairs=progress.repairs,
        prediction_errors_m=progress.errors, unsafe_shares=progress.shares,
        action_goal_distances_m=progress.distances, action_edge_margins_m=progress.margins,
        action_side_margins_m=progress.sides,
        goal_size_m=task.goal_size(world), time_limit_s=float(time_limit_s),
        time_limit_clock=progress.clock, work_rate_steps_per_s=progress.rate,
        work_total_s=progress.work_total_s, decision_work_s=progress.work,
        decision_rest_s=progress.rests, decision_prepared_steps=progress.prepared,
        action_execution_s=progress.executions,
    )


class Executor:
    """The in-process execution side: a stochastic MuJoCo world that runs an action for
    dt, then lets things settle (t_rest, longer up to MAX_SETTLE_S while still moving).

    cell: the execution world as it really is (`reality.draw`): its own scene, physics and
    b, observed with motion-capture noise (drawn from `sensing`) and latency (added to the
    time), commands acting command_latency_s late. None: the planner's model, b, exact.
    on_step(state): called with every STEP_REPORT_S of simulated states (for a video)."""

    STEP_REPORT_S = 0.04  #: s of simulated time between the states given to on_step
    realtime = False  #: simulated here: planning is charged beside it (`lookahead`)
    streamed = None
    on_rest: RestCallback | None = None  #: see `Execution.on_rest`

    def __init__(self, scene: Scene, cfg: PlannerConfig, b: float,
                 rng: np.random.Generator, cell: Cell | None = None,
                 sensing: np.random.Generator | None = None,
                 on_step: Callable[[np.ndarray], None] | None = None) -> None:
        self.cell = cell or Cell(scene, cfg.physics, b)
        self.world = World(self.cell.scene, self.cell.physics, self.cell.com_offsets)
        self.cfg, self.b, self.rng = cfg, self.cell.b, rng
        self.sensing = sensing or np.random.default_rng(0)
        self.rollouts = Rollouts(self.world, nthread=1)
        self.state = self.world.get_state()
        self.on_step = on_step

    def _run(self, ctrl: np.ndarray, b: float = 0.0) -> np.ndarray:
        """Run the (T, NU) commands from the current state (noise of slope b), reporting
        the states to on_step; returns the states (T, nstate)."""
        states = self.rollouts.run(self.state, ctrl[None], b, self.rng if b else None)[0]
        if self.on_step is not None:
            k = max(1, round(self.STEP_REPORT_S / self.world.physics.timestep))
            for state in states[k - 1::k]:
                self.on_step(state)
        self.state = states[-1]
        return states

    def begin(self) -> None:
        """Nothing to wait for: the world starts at rest."""

    def observe(self) -> Observation:
        """The world's state as motion capture gives it: the objects' planar poses with the
        cell's noise (exact in the planner's model)."""
        return self._observed(self.state)

    def _observed(self, state: np.ndarray) -> Observation:
        """State (nstate,) as motion capture gives it (see observe)."""
        c = self.cell
        if c.mocap_noise_m == 0.0 and c.mocap_noise_rad == 0.0:
            return Observation(state)
        poses = self.world.object_poses(state)
        std = np.array([c.mocap_noise_m, c.mocap_noise_m, c.mocap_noise_rad])
        noise = std * self.sensing.standard_normal(poses.shape)
        noisy = self.world.with_poses(state, objects=poses + noise)
        v = slice(self.world.index.qvel0, self.world.index.qvel0 + self.world.model.nv)
        noisy[v] = state[v]  # the speeds stay the world's (rest is judged on them)
        return Observation(noisy)

    def execute(self, action: np.ndarray) -> float:
        """Apply one action; returns the simulated execution time (s) it took. With
        on_rest set, it is called with the observation of the moment from which every
        object rests until t_rest's end, if that comes after the push and before it."""
        cfg, lag = self.cfg, self._lag()
        states = self._run(per_step(action[None, None], cfg.steps_per_action,
                                    cfg.settle_steps)[0], self.b)
        latency = self.cell.mocap_latency_s
        if self.on_rest is not None:
            i = rest_from(self.world, states[cfg.steps_per_action - 1:])
            if i is not None and i < cfg.settle_steps:  # at rest before t_rest ends
                h = self.world.physics.timestep
                seen = self._observed(states[cfg.steps_per_action - 1 + i]).state
                self.on_rest(seen, lag + cfg.dt + i * h + latency)
        return self._settle(cfg.dt + cfg.t_rest) + lag + latency

    def _lag(self) -> float:
        """Let the command latency pass with the old (zero) command; returns it (s)."""
        steps = round(self.cell.command_latency_s / self.world.physics.timestep)
        if steps:
            self._run(np.zeros((steps, NU)))
        return steps * self.world.physics.timestep

    def final_step(self, action: np.ndarray, seconds: float) -> float:
        """Hold action (the grasp) for `seconds`; returns the time (s) it took."""
        h = self.world.physics.timestep
        steps = round(seconds / h)
        self._run(np.broadcast_to(action, (steps, NU)), self.b)
        return steps * h

    def _settle(self, elapsed: float) -> float:
        """Let still-moving objects settle (up to MAX_SETTLE_S more); returns the time (s)."""
        cfg, h = self.cfg, self.world.physics.timestep
        chunk = max(1, round(0.1 / h))
        while not at_rest(self.world, self.state) and elapsed < cfg.dt + cfg.t_rest + MAX_SETTLE_S:
            self._run(np.zeros((chunk, NU)))
            elapsed += chunk * h
        return elapsed

    def close(self) -> None:
        """Release the rollout pool."""
        self.rollouts.close()


def run_episode(scene: Scene, planner: str, b: float, seed: int,
                cfg: PlannerConfig | None = None, time_limit_s: float = TIME_LIMIT_S,
                on_action: Callable[[int, Decision, np.ndarray], None] | None = None,
                reality: Reality | None = None,
                on_step: Callable[[np.ndarray], None] | None = None,
                time_limit_clock: str = WALL, work_rate: float | None = None
                ) -> EpisodeResult:
    """Run one closed-loop episode in this process and return its outcome.

    The planner's evaluation assumes uncertainty b; the execution world is the planner's
    model with the same b unless a `reality` says otherwise (drawn per episode from the
    `cell` stream; the planner is not told). The streams come from `episode_streams(seed)`.
    on_action(i, decision, state_after) is called after each executed action, on_step(state)
    with the execution world's states every Executor.STEP_REPORT_S (for a video).
    time_limit_clock, work_rate: the clock the limit reads and the work clock's steps/s
    (`run_loop`; ValueError if bad, before anything runs).
    """
    check(time_limit_clock, work_rate)
    cfg = cfg or config_of(scene)
    streams = episode_streams(seed)
    reality = reality or Reality()
    plan_world = World(scene, cfg.physics)
    agent = make_policy(planner, plan_world, cfg, b, streams.planner)
    cell = draw(reality, scene, cfg.physics, b, streams.cell)
    executor = Executor(scene, cfg, b, streams.execution, cell, streams.sensing, on_step)
    names = Names.of(scene, planner, b, seed, reality.name)
    try:
        return run_loop(plan_world, agent, executor, cfg, names, time_limit_s,
                        on_action=on_action, time_limit_clock=time_limit_clock,
                        work_rate=work_rate)
    finally:
        agent.close()
        executor.close()
