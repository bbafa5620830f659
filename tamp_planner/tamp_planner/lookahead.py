"""Decide during the previous action: planning hidden behind execution.

While action k runs (dt) and the objects settle (t_rest), the planner already prepares
decision k+1 from the resting state its planning world predicts for the end of action k
(`Planner.predict`, deterministic). Once the observed resting state arrives, it repairs
rather than restarts, by the prediction error e (`prediction_error`, m):

* e <= keep_m: **kept**, the prepared decision as it is;
* e <= replan_m: **re-evaluated**, the prepared candidates judged again from the observed
  state: their whole sequences deterministically, their first actions with the Q samples
  (`Planner.reevaluate`; MPC, one candidate and no sampled evaluation, keeps its action);
* else: **re-planned**, a full decision from the observed state, warm-started with the
  prepared plan.

With `lookahead_prepare` K > 1 it prepares for the distribution, not for one point:
beside the predicted state, from K - 1 representative outcomes of the chosen action's Q
samples (`representatives`), and repairs the one nearest the observation.

With `lookahead_at_rest` the observation comes as soon as every object rests after the
push, within t_rest (`Execution.on_rest`), and the repair runs during what is left of
t_rest: in-process it is charged from then (`rested`); over ROS it runs in the
preparation's thread, and where the objects move again before t_rest ends it is made
again from the observation at the end.

With `lookahead_first_from_scene`, over ROS the first decision is begun from the scene
as its file gives it while the episode starts (`anticipate`), and repaired for the first
observation the same way.

The same pipeline serves every planner. What the robot waits for is charged honestly:
over ROS (`Execution.realtime`) the preparation runs in a thread once the action's
command has been streamed (`Execution.streamed`), during t_rest and the settling, and
the wait is the wall time from the observation to the decision; in-process,
where the execution is itself simulated, the preparation runs after it and the wait is
max(0, preparation - execution) + repair (s).
"""

from __future__ import annotations

import threading
import time
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, replace

import numpy as np

from .planners import Decision, Planner
from .workclock import charged
from .world import World

#: the repairs; FIRST: the episode's first decision, SCRATCH: every decision with the
#: pipeline off (`PlannerConfig.lookahead` false), both made while the robot waits
KEPT, REEVALUATED, REPLANNED = "kept", "re-evaluated", "re-planned"
FIRST, SCRATCH = "first", "scratch"


def _poses(world: World, states: np.ndarray) -> np.ndarray:
    """The planar poses (S, D + 1, 3: x, y, yaw) of the objects and the gripper in each of
    the states (S, nstate)."""
    return np.stack([np.vstack([world.object_poses(s), world.gripper_pose(s)[None, :3]])
                     for s in np.atleast_2d(states)])


def _errors(world: World, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """`prediction_error` between every pose set of a (A, D + 1, 3) and of b (B, D + 1, 3):
    (A, B) m."""
    dpos = np.linalg.norm(b[None, :, :, :2] - a[:, None, :, :2], axis=-1)
    dyaw = np.abs(np.angle(np.exp(1j * (b[None, :, :, 2] - a[:, None, :, 2]))))
    return (dpos + world.physics.noise_yaw_radius * dyaw).max(axis=-1)


def prediction_error(world: World, predicted: np.ndarray, observed: np.ndarray) -> float:
    """How far (m) an observed resting state is from the predicted one: the largest, over
    the objects and the gripper, of the planar position error plus the yaw error at the
    noise's yaw radius (`PhysicsConfig.noise_yaw_radius`, the fingertips)."""
    return float(_errors(world, _poses(world, predicted), _poses(world, observed))[0, 0])


def representatives(world: World, predicted: np.ndarray, outcomes: np.ndarray, k: int
                    ) -> list[np.ndarray]:
    """At most k states (nstate,) to prepare decisions from: the predicted resting state
    first, then outcomes (Q, nstate) chosen greedily to minimise the summed prediction
    error from every outcome to its nearest chosen state (greedy k-medoids). Fewer where
    no further outcome would bring any outcome nearer (b = 0: identical outcomes)."""
    outcomes = np.asarray(outcomes)
    if k <= 1 or len(outcomes) == 0:
        return [predicted]
    points = np.vstack([np.asarray(predicted)[None], outcomes])
    d = _errors(world, _poses(world, points), _poses(world, outcomes))  # (Q + 1, Q)
    chosen, nearest = [0], d[0].copy()
    while len(chosen) < k:
        gains = np.maximum(nearest[None, :] - d, 0.0).sum(axis=1)
        gains[chosen] = 0.0
        best = int(np.argmax(gains))
        if gains[best] <= 1e-9:
            break
        chosen.append(best)
        nearest = np.minimum(nearest, d[best])
    return [points[c] for c in chosen]


@dataclass(frozen=True)
class Prepared:
    """A decision prepared from a state (nstate,) the objects may rest in, and the warm
    start (`Planner.warm`) it left for the decision after it (None where it was the only
    one prepared: the planner holds it still)."""

    predicted: np.ndarray
    decision: Decision
    warm: np.ndarray | None = None


@dataclass(frozen=True)
class Preparation:
    """The decisions prepared during one action, the predicted state's first; compute_s
    (s) and steps (physics steps) they took together, the prediction included."""

    options: tuple[Prepared, ...]
    compute_s: float
    steps: int


@dataclass(frozen=True)
class _Repaired:
    """A preparation's repair for an observation: the decision, its repair kind, the
    prediction error (m) and index of the prepared decision repaired, and the repair's
    time (s) and physics steps."""

    preparation: Preparation
    decision: Decision
    kind: str
    error: float
    index: int
    repair_s: float
    steps: int


class Lookahead:
    """Prepares each next decision during the current action and repairs it on arrival.

    policy: the planner; keep_m, replan_m: the prediction errors (m) up to which a prepared
    decision is kept, then re-evaluated (beyond: re-planned); realtime: prepare in a thread
    beside the execution (over ROS), else after it (in-process, charged as described in the
    module docstring); enabled False: no preparation, every decision from scratch once the
    observation arrives. Use as a context manager, or call close()."""

    @classmethod
    def of(cls, policy: Planner, realtime: bool) -> Lookahead:
        """The pipeline as the planner's settings (`PlannerConfig.lookahead*`) set it."""
        cfg = policy.cfg
        return cls(policy, cfg.lookahead_keep_m, cfg.lookahead_replan_m, realtime,
                   cfg.lookahead)

    def __init__(self, policy: Planner, keep_m: float, replan_m: float,
                 realtime: bool, enabled: bool = True, prepare: int | None = None) -> None:
        self.policy, self.keep_m, self.replan_m = policy, keep_m, replan_m
        self.realtime, self.enabled = realtime, enabled
        #: how many decisions to prepare per action (`PlannerConfig.lookahead_prepare`)
        self.prepare = policy.cfg.lookahead_prepare if prepare is None else int(prepare)
        #: repair from the first resting observation (`PlannerConfig.lookahead_at_rest`)
        self.at_rest = policy.cfg.lookahead_at_rest
        #: the resting observation of the current action, (state, s since it began), and
        #: over real time the repair begun from it (a Future of `_Repaired`); None: none
        self._rest: tuple[np.ndarray, float] | None = None
        self._early: Future | None = None
        self._pool = ThreadPoolExecutor(1, "lookahead") if realtime and enabled else None
        self._pending: Future | tuple | None = None
        #: set once the observation has arrived: a preparation over real time stops there
        self._arrived = threading.Event()
        #: over real time: when (perf_counter s) the current action began, and how long
        #: (s) the last one took, which the preparation's extra decisions must fit in
        self._began, self._expected_s = 0.0, 0.0

    def __enter__(self) -> Lookahead:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Wait for a preparation still running (its result is dropped)."""
        self._arrived.set()
        if isinstance(self._pending, Future):
            self._pending.exception()
        self._pending = None
        if self._pool is not None:
            self._pool.shutdown(wait=True)

    def anticipate(self, state: np.ndarray) -> None:
        """Over real time, with `lookahead_first_from_scene`: begin the episode's first
        decision from `state` (nstate,), the scene as its file gives it, before anything
        is observed; `first` repairs it for the first observation. Otherwise nothing."""
        if self._pool is None or not self.policy.cfg.lookahead_first_from_scene:
            return
        self._arrived.clear()
        self._began = time.perf_counter()
        self._pending = self._pool.submit(self._prepare, np.array(state), None)

    def first(self, state: np.ndarray, kind: str = FIRST) -> Decision:
        """The episode's first decision: from scratch, the robot waiting for all of it, or
        the one `anticipate` began, repaired for the observed state (nstate,) as `finish`
        repairs (its info's anticipated: how; prediction_error_m: the scene's pose error)."""
        if isinstance(self._pending, Future):
            t0 = time.perf_counter()
            pending, self._pending = self._pending, None
            repaired = self._repair(pending.result(), state)
            prep = repaired.preparation
            decision = _annotate(repaired.decision, kind, repaired.error,
                                 time.perf_counter() - t0, prep.compute_s + repaired.repair_s,
                                 prep.steps + repaired.steps, prep.steps)
            decision.info.update(anticipated=repaired.kind)
            return decision
        steps0 = self.policy.rollouts.steps_simulated
        decision = self.policy.decide(state)
        return _annotate(decision, kind, None, decision.decision_time_s,
                         decision.decision_time_s, self.policy.rollouts.steps_simulated - steps0,
                         0)

    def start(self, state: np.ndarray, action: np.ndarray,
              gate: threading.Event | None = None, outcomes: np.ndarray | None = None
              ) -> None:
        """Begin preparing the decision after `action` (NU,) runs from `state` (nstate,);
        over real time, once `gate` is set (the command has been streamed: planning beside
        the stream held the GIL long enough to open a 350 ms gap in it). outcomes: the
        action's sampled resting states (Q, nstate), where more than one decision is
        prepared (`representatives`)."""
        outcomes = None if outcomes is None or self.prepare <= 1 else np.array(outcomes)
        self._arrived.clear()
        self._began = time.perf_counter()
        self._rest, self._early = None, None
        if self._pool is not None:  # over real time, beside the action
            self._pending = self._pool.submit(self._prepare, state, action, gate, outcomes)
        else:  # in-process (or the pipeline off): at finish()
            self._pending = (np.array(state), np.array(action), None, outcomes)

    def _prepare(self, state: np.ndarray, action: np.ndarray | None,
                 gate: threading.Event | None = None, outcomes: np.ndarray | None = None
                 ) -> Preparation:
        """The decisions from the predicted state (action None: state itself, `anticipate`)
        and, with outcomes, from their representatives; over real time the ones after the
        first only while another decision as long as the last fits before the action is
        expected to end (as long as the last action took) and the observation has not
        arrived. Each starts from the same warm start. A planner in a process of its own
        (`PlannerConfig.planner_process`) holds no lock of the stream's: it starts at once,
        not at the gate."""
        if gate is not None and not self.policy.cfg.planner_process:
            gate.wait()
        policy = self.policy
        t0, steps0 = time.perf_counter(), policy.rollouts.steps_simulated
        predicted = state if action is None else policy.predict(state, action)
        states = ([predicted] if outcomes is None else
                  representatives(policy.world, predicted, outcomes, self.prepare))
        if len(states) == 1:  # the paper's pipeline: no warm start to set aside
            return Preparation((Prepared(predicted, policy.decide(predicted)),),
                               time.perf_counter() - t0,
                               policy.rollouts.steps_simulated - steps0)
        warm, options, last_s = policy.warm, [], 0.0
        for s in states:
            if options and self.realtime and (
                    self._arrived.is_set()
                    or time.perf_counter() + last_s > self._began + self._expected_s):
                break
            t1 = time.perf_counter()
            policy.warm = warm
            options.append(Prepared(s, policy.decide(s), policy.warm))
            last_s = time.perf_counter() - t1
        return Preparation(tuple(options), time.perf_counter() - t0,
                           policy.rollouts.steps_simulated - steps0)

    def rested(self, observed: np.ndarray | None, at_s: float) -> None:
        """The objects rest, observed in state (nstate,) at_s (s) after the action began
        (`Execution.on_rest`): repair from it now, over real time in the preparation's
        thread once the preparation is done (in-process at finish(), charged from at_s).
        None: they moved again, and finish() repairs from its own observation."""
        if self._pending is None or not self.enabled or not self.at_rest:
            return
        if observed is None:
            self._rest = None
            return
        self._rest = (np.array(observed), float(at_s))
        if isinstance(self._pending, Future):
            self._arrived.set()  # further prepared decisions stop here
            self._early = self._pool.submit(self._repair_after, self._pending,
                                            self._rest[0])

    def _repair_after(self, preparation: Future, observed: np.ndarray) -> _Repaired:
        """Over real time, in the preparation's thread: its repair for `observed`."""
        return self._repair(preparation.result(), observed)

    def _repair(self, preparation: Preparation, observed: np.ndarray) -> _Repaired:
        """The prepared decision nearest the observed state (nstate,), kept, re-evaluated
        or re-planned by its prediction error."""
        t1, steps0 = time.perf_counter(), self.policy.rollouts.steps_simulated
        world = self.policy.world
        errors = _errors(world, _poses(world, np.array([p.predicted for p in
                                                        preparation.options])),
                         _poses(world, observed))[:, 0]
        index = int(np.argmin(errors))
        prepared, error = preparation.options[index], float(errors[index])
        if len(preparation.options) > 1:  # the warm start the chosen one's decide left
            self.policy.warm = prepared.warm
        if error <= self.keep_m:
            kind, decision = KEPT, prepared.decision
        elif error <= self.replan_m:
            decision = self.policy.reevaluate(prepared.decision, observed)
            kind = KEPT if decision is prepared.decision else REEVALUATED
        else:
            kind, decision = REPLANNED, self.policy.replan(prepared.decision, observed)
        return _Repaired(preparation, decision, kind, error, index,
                         time.perf_counter() - t1,
                         self.policy.rollouts.steps_simulated - steps0)

    def finish(self, observed: np.ndarray, execution_s: float) -> Decision:
        """The decision for the observed resting state (nstate,), repaired from the prepared
        one (or, at rest, from the resting observation `rested` was given); execution_s:
        how long (s) the action and the settling took. Its info holds repair,
        prediction_error_m (to the nearest prepared state), wait_s, compute_s, steps,
        prepared_steps (those of them simulated before the observation: the preparation's),
        prepared (how many decisions were), prepared_index (which was repaired; 0: the
        predicted state's) and rest_s (when, in s since the action began, the observation
        it was repaired from came at rest; None: at the end)."""
        t0 = time.perf_counter()
        pending, self._pending = self._pending, None
        rest, early, self._rest, self._early = self._rest, self._early, None, None
        if pending is None:
            raise RuntimeError("finish() without start()")
        if not self.enabled:
            return self.first(observed, SCRATCH)
        if isinstance(pending, Future):
            self._arrived.set()  # the preparation beside the action stops here
            if early is not None:
                repaired = early.result()  # also where it no longer counts: no race
                if rest is None:  # they moved again: from this observation, both counted
                    again = self._repair(repaired.preparation, observed)
                    repaired = replace(again, repair_s=again.repair_s + repaired.repair_s,
                                       steps=again.steps + repaired.steps)
            else:
                repaired = self._repair(pending.result(), observed)
            wait = time.perf_counter() - t0
        else:
            preparation = self._prepare(*pending)
            repaired = self._repair(preparation, rest[0] if rest else observed)
            wait = charged(preparation.compute_s, repaired.repair_s, execution_s,
                           None if rest is None else rest[1])
        self._expected_s = execution_s
        preparation = repaired.preparation
        decision = _annotate(repaired.decision, repaired.kind, repaired.error, wait,
                             preparation.compute_s + repaired.repair_s,
                             preparation.steps + repaired.steps, preparation.steps)
        decision.info.update(prepared=len(preparation.options),
                             prepared_index=repaired.index,
                             rest_s=None if rest is None else round(rest[1], 4))
        return decision


def _annotate(decision: Decision, kind: str, error: float | None, wait_s: float, compute_s: float,
              steps: int, prepared_steps: int) -> Decision:
    """The decision with its pipeline figures in info (and decision_time_s = compute_s)."""
    decision.decision_time_s = compute_s
    decision.info.update(repair=kind, prediction_error_m=error, wait_s=wait_s,
                         compute_s=compute_s, steps=int(steps),
                         prepared_steps=int(prepared_steps))
    return decision
