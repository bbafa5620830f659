"""A closed-loop episode in one process: planning world + stochastic execution world.

The planner decides on its own planning world (deterministic optimizer, stochastic
evaluation with its own random stream). The chosen action runs for dt on a separate
execution world with velocity noise from another stream, then the objects settle for
t_rest (longer, up to MAX_SETTLE_S, if they are still moving) before the next decision.

Outcomes: success = the target's centre inside the goal circle with every object at
rest (push), or the target held by the closed fingers (clutter: once it rests in the
hand, the fingers close, see `grasp`); failure "dropped" = an object's centre left the
table top or it fell; "grasp_missed" = the fingers closed without holding the target;
"timeout" = planning plus execution time passed the limit (180 s, Sec. 8.1).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import asdict, dataclass, field

import numpy as np

from .config import TIME_LIMIT_S, PlannerConfig, task_config
from .cost import push_terminal
from .grasp import close_action, close_duration, grasp_errors, holds, in_hand
from .planners import Decision, make_planner
from .rollout import Rollouts
from .scene import Scene
from .world import NU, World

REST_SPEED = 0.01  #: m/s; below this an object counts as at rest. chosen.
MAX_SETTLE_S = 1.0  #: extra settling allowed after t_rest before deciding anyway (s). chosen.
FALL_DEPTH = 0.02  #: an object this far (m) below its resting height has fallen. chosen.


@dataclass
class EpisodeResult:
    """What `tamp episode --json` prints. Times in s, speeds in m/s."""

    task: str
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
    decision_times_s: list[float] = field(default_factory=list)
    final_goal_distance_m: float = 0.0
    scene: str = ""
    dropped_objects: list[str] = field(default_factory=list)  #: names, when failure is dropped

    def to_dict(self) -> dict:
        """Plain dict for JSON."""
        return asdict(self)


def dropped_objects(world: World, state: np.ndarray,
                    heights: np.ndarray | None = None) -> list[str]:
    """Names of the objects whose centre is off the table top or that fell below their
    rest height. heights: (D,) the objects' centre heights (m) where they are observed
    apart from the state (motion capture); None takes them from the state."""
    pos = world.object_positions(state)
    off = world.scene.table.distance_outside(pos[:, :2]) > 0
    fell = (pos[:, 2] if heights is None else np.asarray(heights)) < world.rest_z - FALL_DEPTH
    return [n for n, bad in zip(world.object_names, off | fell, strict=True) if bad]


def dropped(world: World, state: np.ndarray) -> bool:
    """True if any object's centre is off the table top or it fell below its rest height."""
    return bool(dropped_objects(world, state))


def goal_distance(world: World, state: np.ndarray) -> float:
    """How far (m) the target is from done: outside the goal circle (push; 0 inside), or
    from the hand point (clutter, d_T)."""
    if world.scene.task == "clutter":
        return float(grasp_errors(world, state)[0])
    return float(np.sqrt(push_terminal(world, state)))


def ready(world: World, state: np.ndarray) -> bool:
    """The task is done (push) or ready for the grasp (clutter), with everything at rest."""
    if world.scene.task == "clutter":
        return in_hand(world, state) and at_rest(world, state)
    return goal_distance(world, state) == 0.0 and at_rest(world, state)


def at_rest(world: World, state: np.ndarray) -> bool:
    """All objects slower than REST_SPEED."""
    return bool(np.all(world.object_speeds(state) < REST_SPEED))


def judge(world: World, state: np.ndarray) -> str | None:
    """After an action: 'dropped', 'ready' (see `ready`) or None (carry on)."""
    if dropped(world, state):
        return "dropped"
    return "ready" if ready(world, state) else None


def grasp_verdict(world: World, state: np.ndarray) -> str:
    """The outcome once ready (after the grasp, for clutter): 'success', 'dropped' or
    'grasp_missed'."""
    if dropped(world, state):
        return "dropped"
    if world.scene.task == "clutter" and not holds(world, state):
        return "grasp_missed"
    return "success"


class Executor:
    """The stochastic execution world: runs an action for dt, then lets things settle."""

    def __init__(self, scene: Scene, cfg: PlannerConfig, b: float,
                 rng: np.random.Generator) -> None:
        self.world = World(scene, cfg.physics)
        self.cfg, self.b, self.rng = cfg, b, rng
        self.rollouts = Rollouts(self.world, nthread=1)
        self.state = self.world.get_state()

    def execute(self, action: np.ndarray) -> float:
        """Apply one action; returns the simulated execution time (s) it took."""
        cfg = self.cfg
        _, settled = self.rollouts.sequences(self.state, action[None, None], np.ones(1, int),
                                             cfg.steps_per_action, cfg.settle_steps,
                                             self.b, self.rng)
        self.state = settled[0]
        return self._settle(cfg.dt + cfg.t_rest)

    def grasp(self) -> float:
        """Close the fingers on what is in the hand; returns the time (s) it took."""
        cfg = self.cfg
        seconds = close_duration(self.world, cfg.max_finger_speed)
        steps = round(seconds / cfg.physics.timestep)
        ctrl = np.broadcast_to(close_action(cfg.max_finger_speed), (1, steps, NU))
        self.state = self.rollouts.run(self.state, ctrl, self.b, self.rng)[0, -1]
        return steps * cfg.physics.timestep

    def _settle(self, elapsed: float) -> float:
        """Let still-moving objects settle (up to MAX_SETTLE_S more); returns the time (s)."""
        cfg = self.cfg
        chunk = max(1, round(0.1 / cfg.physics.timestep))
        while not at_rest(self.world, self.state) and elapsed < cfg.dt + cfg.t_rest + MAX_SETTLE_S:
            states = self.rollouts.run(self.state, np.zeros((1, chunk, NU)))
            self.state = states[0, -1]
            elapsed += chunk * cfg.physics.timestep
        return elapsed

    def close(self) -> None:
        """Release the rollout pool."""
        self.rollouts.close()


def run_episode(scene: Scene, planner: str, b: float, seed: int,
                cfg: PlannerConfig | None = None, time_limit_s: float = TIME_LIMIT_S,
                on_action: Callable[[int, Decision, np.ndarray], None] | None = None,
                ) -> EpisodeResult:
    """Run one closed-loop episode and return its outcome.

    The planner's evaluation assumes the same uncertainty b as the execution world.
    Random streams for planner and execution are both derived from `seed`.
    on_action(i, decision, state_after) is called after each executed action.
    """
    cfg = cfg or task_config(scene.task)
    plan_rng, exec_rng = (np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(2))
    plan_world = World(scene, cfg.physics)
    agent = make_planner(planner, plan_world, cfg, b, plan_rng)
    executor = Executor(scene, cfg, b, exec_rng)
    speeds: list[float] = []
    decisions: list[float] = []
    planning = execution = 0.0
    failure: str | None = None
    success = False  # set with failure when the loop ends
    try:
        while True:
            decision = agent.decide(executor.state)
            planning += decision.decision_time_s
            decisions.append(decision.decision_time_s)
            execution += executor.execute(decision.action)
            speeds.append(decision.speed)
            if on_action is not None:
                on_action(len(speeds), decision, executor.state)
            verdict = judge(executor.world, executor.state)
            if verdict != "dropped" and planning + execution >= time_limit_s:
                verdict = "timeout"  # success counts only within the limit (Sec. 8.1)
            if verdict == "ready":
                if scene.task == "clutter":
                    execution += executor.grasp()
                verdict = grasp_verdict(executor.world, executor.state)
            if verdict is not None:
                success, failure = verdict == "success", None if verdict == "success" else verdict
                break
    finally:
        agent.close()
        executor.close()
    return EpisodeResult(
        task=str(scene.meta.get("generator", scene.task)), planner=planner,
        uncertainty_b=b, seed=seed, success=success, failure=failure, n_actions=len(speeds),
        action_speeds=[round(s, 4) for s in speeds], total_time_s=planning + execution,
        planning_time_s=planning, execution_time_s=execution, decision_times_s=decisions,
        final_goal_distance_m=goal_distance(executor.world, executor.state), scene=scene.name,
        dropped_objects=dropped_objects(executor.world, executor.state),
    )
