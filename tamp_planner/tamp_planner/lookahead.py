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
from dataclasses import dataclass

import numpy as np

from .planners import Decision, Planner
from .world import World

#: the repairs; FIRST: the episode's first decision, SCRATCH: every decision with the
#: pipeline off (`PlannerConfig.lookahead` false), both made while the robot waits
KEPT, REEVALUATED, REPLANNED = "kept", "re-evaluated", "re-planned"
FIRST, SCRATCH = "first", "scratch"


def prediction_error(world: World, predicted: np.ndarray, observed: np.ndarray) -> float:
    """How far (m) an observed resting state is from the predicted one: the largest, over
    the objects and the gripper, of the planar position error plus the yaw error at the
    noise's yaw radius (`PhysicsConfig.noise_yaw_radius`, the fingertips)."""
    def poses(s: np.ndarray) -> np.ndarray:  # (D + 1, 3) x, y, yaw
        return np.vstack([world.object_poses(s), world.gripper_pose(s)[None, :3]])

    p, o = poses(np.asarray(predicted)), poses(np.asarray(observed))
    dyaw = np.abs(np.angle(np.exp(1j * (o[:, 2] - p[:, 2]))))
    err = np.linalg.norm(o[:, :2] - p[:, :2], axis=1) + world.physics.noise_yaw_radius * dyaw
    return float(err.max())


@dataclass(frozen=True)
class Prepared:
    """A decision prepared from a predicted state (nstate,); compute_s (s) and steps (physics
    steps) it took, the prediction included."""

    predicted: np.ndarray
    decision: Decision
    compute_s: float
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
                 realtime: bool, enabled: bool = True) -> None:
        self.policy, self.keep_m, self.replan_m = policy, keep_m, replan_m
        self.realtime, self.enabled = realtime, enabled
        self._pool = ThreadPoolExecutor(1, "lookahead") if realtime and enabled else None
        self._pending: Future | tuple[np.ndarray, np.ndarray] | None = None

    def __enter__(self) -> Lookahead:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Wait for a preparation still running (its result is dropped)."""
        if isinstance(self._pending, Future):
            self._pending.exception()
        self._pending = None
        if self._pool is not None:
            self._pool.shutdown(wait=True)

    def first(self, state: np.ndarray, kind: str = FIRST) -> Decision:
        """A decision from scratch (the episode's first): the robot waits for all of it."""
        steps0 = self.policy.rollouts.steps_simulated
        decision = self.policy.decide(state)
        return _annotate(decision, kind, None, decision.decision_time_s,
                         decision.decision_time_s, self.policy.rollouts.steps_simulated - steps0,
                         0)

    def start(self, state: np.ndarray, action: np.ndarray,
              gate: threading.Event | None = None) -> None:
        """Begin preparing the decision after `action` (NU,) runs from `state` (nstate,);
        over real time, once `gate` is set (the command has been streamed: planning beside
        the stream held the GIL long enough to open a 350 ms gap in it)."""
        if self._pool is not None:  # over real time, beside the action
            self._pending = self._pool.submit(self._prepare, state, action, gate)
        else:  # in-process (or the pipeline off): at finish()
            self._pending = (np.array(state), np.array(action))

    def _prepare(self, state: np.ndarray, action: np.ndarray,
                 gate: threading.Event | None = None) -> Prepared:
        if gate is not None:
            gate.wait()
        t0, steps0 = time.perf_counter(), self.policy.rollouts.steps_simulated
        predicted = self.policy.predict(state, action)
        decision = self.policy.decide(predicted)
        return Prepared(predicted, decision, time.perf_counter() - t0,
                        self.policy.rollouts.steps_simulated - steps0)

    def finish(self, observed: np.ndarray, execution_s: float) -> Decision:
        """The decision for the observed resting state (nstate,), repaired from the prepared
        one; execution_s: how long (s) the action and the settling took. Its info holds
        repair, prediction_error_m, wait_s, compute_s, steps and prepared_steps (those of
        them simulated before the observation: the preparation's)."""
        t0 = time.perf_counter()
        pending, self._pending = self._pending, None
        if pending is None:
            raise RuntimeError("finish() without start()")
        if not self.enabled:
            return self.first(observed, SCRATCH)
        if isinstance(pending, Future):
            prepared = pending.result()
        else:
            prepared = self._prepare(*pending)
        t1, steps0 = time.perf_counter(), self.policy.rollouts.steps_simulated
        error = prediction_error(self.policy.world, prepared.predicted, observed)
        if error <= self.keep_m:
            kind, decision = KEPT, prepared.decision
        elif error <= self.replan_m:
            decision = self.policy.reevaluate(prepared.decision, observed)
            kind = KEPT if decision is prepared.decision else REEVALUATED
        else:
            kind, decision = REPLANNED, self.policy.replan(prepared.decision, observed)
        repair_s = time.perf_counter() - t1
        if self.realtime:
            wait = time.perf_counter() - t0
        else:
            wait = max(0.0, prepared.compute_s - execution_s) + repair_s
        steps = prepared.steps + self.policy.rollouts.steps_simulated - steps0
        return _annotate(decision, kind, error, wait, prepared.compute_s + repair_s, steps,
                         prepared.steps)


def _annotate(decision: Decision, kind: str, error: float | None, wait_s: float, compute_s: float,
              steps: int, prepared_steps: int) -> Decision:
    """The decision with its pipeline figures in info (and decision_time_s = compute_s)."""
    decision.decision_time_s = compute_s
    decision.info.update(repair=kind, prediction_error_m=error, wait_s=wait_s,
                         compute_s=compute_s, steps=int(steps),
                         prepared_steps=int(prepared_steps))
    return decision
