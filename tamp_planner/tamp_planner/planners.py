"""Alg. 1 (TAMPC, the online MDP solver) and the baselines of Sec. 7 (UAMPC, MPC).

A planner is given the observed state (objects at rest) and returns a `Decision`: the
action to execute for dt seconds, with what it considered, for logs and /tamp/plan.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .actions import get_action_sequences, quasi_static_sequence
from .config import PlannerConfig
from .cost import edge_distance, trajectory_costs
from .optimizer import Optimized, TrajectoryOptimizer
from .prior import VariantRollouts, load_prior
from .rollout import Rollouts
from .world import NU, World

PLANNERS = ("tampc", "uampc", "mpc")


@dataclass
class Decision:
    """One decision of a planner.

    action: (NU,) velocity command for dt seconds; values: (N,) the value V^i of each
    candidate's first action (Alg. 1 line 9; MPC: its optimized cost); chosen: index of the
    executed candidate; candidates: the optimized sequences; samples: (N, Q, nstate) the
    stochastic next states per candidate (empty for MPC); decision_time_s: wall time.
    """

    action: np.ndarray
    values: np.ndarray
    chosen: int
    candidates: Optimized
    samples: np.ndarray
    decision_time_s: float
    info: dict = field(default_factory=dict)

    @property
    def speed(self) -> float:
        """Linear speed of the chosen action (m/s)."""
        return float(np.linalg.norm(self.action[:2]))


class Planner:
    """Shared plumbing: a planning world, its rollout pool, the optimizer, an rng."""

    name = "base"
    #: whether it judges actions by sampled outcomes (only then do a prior's variants,
    #: `param_prior`, serve it)
    samples_outcomes = False

    def __init__(self, world: World, cfg: PlannerConfig, b: float,
                 rng: np.random.Generator, rollouts: Rollouts | None = None) -> None:
        if cfg.physics != world.physics:
            raise ValueError("the planner's settings and its planning world disagree on the "
                             f"physics: {cfg.physics} against {world.physics}")
        self.world, self.cfg, self.b, self.rng = world, cfg, float(b), rng
        self.task = world.task
        self.rollouts = rollouts or Rollouts(world, cfg.nthread)
        self.optimizer = TrajectoryOptimizer(world, self.rollouts, cfg)
        self._warm: np.ndarray | None = None
        #: where the Q samples run: the nominal pool, or variants drawn from a prior
        self.sample_pool: Rollouts | VariantRollouts = self.rollouts
        if cfg.prior is not None and self.samples_outcomes:
            self.sample_pool = VariantRollouts(world, load_prior(cfg.prior),
                                               cfg.param_variants, rng.spawn(1)[0],
                                               cfg.nthread, self.rollouts)

    @property
    def warm(self) -> np.ndarray | None:
        """The warm start the next decision begins from: the rest (n, NU) of the last
        chosen sequence (a copy), or None before the first decision."""
        return None if self._warm is None else self._warm.copy()

    @warm.setter
    def warm(self, controls: np.ndarray | None) -> None:
        self._warm = None if controls is None else np.array(controls, dtype=float)

    def close(self) -> None:
        """Release the rollout threads."""
        self.rollouts.close()
        if self.sample_pool is not self.rollouts:
            self.sample_pool.close()

    def decide(self, state: np.ndarray) -> Decision:
        """Choose the next action from the observed state (nstate,)."""
        t0 = time.perf_counter()
        decision = self._decide(np.asarray(state, dtype=float))
        decision.decision_time_s = time.perf_counter() - t0
        return decision

    def _decide(self, state: np.ndarray) -> Decision:
        raise NotImplementedError

    def predict(self, state: np.ndarray, action: np.ndarray) -> np.ndarray:
        """The state (nstate,) the planning world predicts, deterministically, once `action`
        (NU,) has run for dt from `state` (nstate,) and the objects have settled t_rest."""
        cfg = self.cfg
        _, settled = self.rollouts.sequences(np.asarray(state, dtype=float),
                                             np.asarray(action, dtype=float)[None, None],
                                             np.ones(1, dtype=int), cfg.steps_per_action,
                                             cfg.settle_steps)
        return settled[0]

    def reevaluate(self, decision: Decision, state: np.ndarray) -> Decision:
        """A decision prepared from a predicted state, chosen again from the observed state
        (nstate,). Here: the same decision (one candidate, no sampled evaluation: MPC)."""
        return decision

    def replan(self, decision: Decision, state: np.ndarray) -> Decision:
        """A full decision from the observed state (nstate,), warm-started with the plan of
        a decision prepared from a predicted state."""
        opt, c = decision.candidates, decision.chosen
        self._warm = opt.controls[c, : opt.lengths[c]].copy()
        return self.decide(state)


class TAMPC(Planner):
    """Task-adaptive MPC: Alg. 1 with candidates from n_min to n_max actions."""

    name = "tampc"
    samples_outcomes = True

    def _candidates(self, state: np.ndarray) -> list[np.ndarray]:
        cfg = self.cfg
        warm = self._warm is not None and len(self._warm) > 0
        fresh = get_action_sequences(self.world, state, cfg.n_min, cfg.n_max,
                                     cfg.n_candidates - 1 if warm else cfg.n_candidates,
                                     cfg.dt, self.task.path(self.world, state)
                                     ) if cfg.n_candidates > int(warm) else []
        return ([self._warm] if warm else []) + fresh + self._recovery(state)

    def _recovery(self, state: np.ndarray) -> list[np.ndarray]:
        """`risk_recovery` candidates back into the safe zone, where the target is in the
        margin (`Task.recovery_path`); else none."""
        cfg = self.cfg
        path = self.task.recovery_path(self.world, state) if cfg.risk_recovery else None
        if path is None:
            return []
        return get_action_sequences(self.world, state, cfg.n_min, cfg.n_max,
                                    cfg.risk_recovery, cfg.dt, path)

    def evaluate_first_actions(self, state: np.ndarray, first: np.ndarray,
                               rest: np.ndarray | None = None
                               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Alg. 1 lines 4-9 for N first actions (N, NU): Q stochastic next states each,
        judged after dt + t_rest. Returns (mean running cost (N,), samples (N, Q, nstate),
        which may be chosen (N,) bool).

        With `q_halving`, successive halving: Q/4 samples each first, then the better half
        (by mean cost plus `rest` (N,), their values beyond) gets twice as many, until the
        survivors have Q. An eliminated candidate's mean is over its fewer samples (its
        samples repeat them to fill Q), and it may not be chosen."""
        cfg, n = self.cfg, len(first)
        if not cfg.q_halving or n == 1:
            costs, samples = self._sample_first(state, first, cfg.q_samples)
            return costs.mean(axis=1), samples, np.ones(n, dtype=bool)
        sums, counts = np.zeros(n), np.zeros(n, dtype=int)
        samples = np.empty((n, cfg.q_samples, len(state)))
        alive, target = np.arange(n), max(1, cfg.q_samples // 4)
        rest = np.zeros(n) if rest is None else np.asarray(rest)
        while True:
            k = target - counts[alive[0]]
            costs, drawn = self._sample_first(state, first[alive], k)
            samples[alive, counts[alive[0]]: target] = drawn
            sums[alive] += costs.sum(axis=1)
            counts[alive] = target
            if target >= cfg.q_samples or len(alive) == 1:
                break
            order = np.argsort(sums[alive] / target + rest[alive], kind="stable")
            alive = alive[order[: (len(alive) + 1) // 2]]
            target = min(cfg.q_samples, 2 * target)
        mean = sums / counts
        for i in np.flatnonzero(counts < cfg.q_samples):
            samples[i] = np.resize(samples[i, : counts[i]], samples[i].shape)
        return mean, samples, np.isin(np.arange(n), alive)

    def _sample_first(self, state: np.ndarray, first: np.ndarray, q: int
                      ) -> tuple[np.ndarray, np.ndarray]:
        """q stochastic outcomes of each of the first actions (M, NU) after dt + t_rest:
        running costs (M, q) and settled states (M, q, nstate)."""
        cfg = self.cfg
        controls = np.repeat(first, q, axis=0)[:, None, :]
        ones = np.ones(len(controls), dtype=int)
        bounds, settled = self.sample_pool.sequences(state, controls, ones,
                                                     cfg.steps_per_action, cfg.settle_steps,
                                                     self.b, self.rng)
        costs = trajectory_costs(self.world, bounds, ones, cfg.weights, settled,
                                 with_terminal=False)
        return costs.total.reshape(len(first), q), settled.reshape(len(first), q, -1)

    def _decide(self, state: np.ndarray) -> Decision:
        return self._choose(state, self.optimizer.optimize(state, self._candidates(state),
                                                           self.rng))

    def _choose(self, state: np.ndarray, opt: Optimized,
                may_fall_back: bool = True) -> Decision | None:
        """Alg. 1 lines 4-10: the optimized candidates' first actions judged from `state`
        with the Q samples; the best one, and the rest of its sequence as the warm start.
        With may_fall_back false: None where the fallback would be taken."""
        first = opt.controls[:, 0]
        running, samples, eligible = self.evaluate_first_actions(state, first, opt.values[:, 0])
        values = running + opt.values[:, 0]
        chosen, share = self.screen(state, first, values, samples, eligible)
        action, info = first[chosen].copy(), {}
        falls_back = self.cfg.risk_fallback and share > self.cfg.risk_unsafe_share
        if falls_back and not may_fall_back:
            return None
        if falls_back:
            chosen, action, drawn, info = self.fallback(state, first, values, opt.values[:, 0],
                                                        samples)
            samples = samples.copy()
            samples[chosen] = drawn
        self._warm = opt.controls[chosen, 1: opt.lengths[chosen]].copy()
        return Decision(action, values, chosen, opt, samples, 0.0,
                        {"iterations": opt.iterations, "n_actions": opt.lengths.tolist(),
                         "unsafe_share": share, **info})

    def unsafe_share(self, samples: np.ndarray, buffer: float | None = None) -> np.ndarray:
        """(...,) the share of sampled states (..., Q, nstate) with an object outside the
        safe zone shrunk by `buffer` m (default `risk_buffer_m`; d_P > 0: beyond the margin,
        or fallen). buffer = -safe_margin: off the table itself, or fallen."""
        buffer = self.cfg.risk_buffer_m if buffer is None else buffer
        d = edge_distance(self.world, self.world.object_positions(samples), buffer)
        return (d > 0).any(axis=-1).mean(axis=-1)

    def screen(self, state: np.ndarray, first: np.ndarray, values: np.ndarray,
               samples: np.ndarray, eligible: np.ndarray) -> tuple[int, float]:
        """The candidate to execute and its unsafe share: the eligible one of least value
        (Alg. 1 line 10) that meets the chance constraint `risk_unsafe_share`, over its Q
        samples and up to `risk_confirm_samples` per m/s more drawn now; then those
        successive halving eliminated, by their partial values; where none meets it, the
        least risky.
        first: (N, NU); values: (N,); samples: (N, Q, nstate)."""
        cfg = self.cfg
        order = [int(i) for i in np.lexsort((values, ~eligible))]
        if cfg.risk_unsafe_share >= 1.0:
            return order[0], float(self.unsafe_share(samples[order[0]]))
        judged: dict[int, float] = {}
        for i in order:
            share = self._judged_share(state, first[i], samples[i])
            if share <= cfg.risk_unsafe_share:
                return i, share
            judged[i] = share
        best = min(judged, key=lambda i: (judged[i], values[i]))
        return best, judged[best]

    def _judged_share(self, state: np.ndarray, action: np.ndarray, drawn: np.ndarray,
                      buffer: float | None = None, at_least: int = 0) -> float:
        """The unsafe share (`unsafe_share`'s buffer) of first action (NU,) over its samples
        `drawn` (Q, nstate) and, where those meet the chance constraint, its confirmation
        samples, at least `at_least` samples in all (only those where `drawn` ends far from
        every edge: `risk_confirm_near_m`): how the screen and the fallback judge each
        option."""
        share = float(self.unsafe_share(drawn, buffer))
        extra = self._confirmations(action, at_least - len(drawn))
        if self._far_from_edges(drawn, buffer):
            extra = max(0, at_least - len(drawn))
        if extra > 0 and share <= self.cfg.risk_unsafe_share:
            share = self._confirm(state, action, share, len(drawn), extra, buffer)
        return share

    def _far_from_edges(self, drawn: np.ndarray, buffer: float | None) -> bool:
        """Whether every sample of `drawn` (Q, nstate) ends farther than
        `risk_confirm_near_m` inside the zone `unsafe_share`'s buffer judges (False where
        that setting is 0: every candidate is confirmed)."""
        near = self.cfg.risk_confirm_near_m
        if near <= 0.0:
            return False
        buffer = self.cfg.risk_buffer_m if buffer is None else buffer
        return float(self.unsafe_share(drawn, buffer + near)) == 0.0

    def _confirmations(self, action: np.ndarray, at_least: int = 0) -> int:
        """How many confirmation samples first action (NU,) gets: risk_confirm_samples per
        m/s of its speed, rounded up, and at least `at_least`; none where every sample is
        the same outcome (b = 0 and no prior: more of them would repeat the Q samples'
        verdict)."""
        if self.b == 0.0 and self.sample_pool is self.rollouts:
            return 0
        per_speed = math.ceil(self.cfg.risk_confirm_samples * np.linalg.norm(action[:2]) - 1e-9)
        return max(per_speed, at_least)

    #: confirmation samples are drawn in this many batches, stopping at the first batch
    #: after which the candidate can no longer meet the constraint
    CONFIRM_BATCHES = 4

    def _confirm(self, state: np.ndarray, action: np.ndarray, share: float, q: int,
                 extra: int, buffer: float | None = None) -> float:
        """The unsafe share (`unsafe_share`'s buffer) of first action (NU,) over its q
        samples (of share `share`) and up to `extra` more drawn now; early, once it exceeds
        risk_unsafe_share for good."""
        limit = self.cfg.risk_unsafe_share * (q + extra)
        unsafe, drawn = share * q, 0
        size = math.ceil(extra / self.CONFIRM_BATCHES)
        while drawn < extra and unsafe <= limit:
            k = min(size, extra - drawn)
            _, more = self._sample_first(state, action[None], k)
            unsafe += float(self.unsafe_share(more[0], buffer)) * k
            drawn += k
        return unsafe / (q + drawn)

    #: the fallback's slower versions of each candidate's first action: its velocity times
    #: these, for the same dt (noise grows with ||u||, Eq. 11, and a shorter push ends nearer)
    FALLBACK_SCALES = (0.5, 0.25)

    def fallback(self, state: np.ndarray, first: np.ndarray, values: np.ndarray,
                 rest: np.ndarray, samples: np.ndarray
                 ) -> tuple[int, np.ndarray, np.ndarray, dict]:
        """Where no candidate meets the chance constraint on the safe zone (the object is
        in the margin, or every push may put it there): first keep it on the table. The
        same constraint on dropping it (a sample off the table or fallen, with its
        confirmation samples, at least risk_fallback_samples in all), over the candidates'
        first actions, then their slower versions (FALLBACK_SCALES), the fastest first and
        by value within a speed (running cost over their samples plus the rest of the
        candidate's value, `rest` (N,)): slow down only as far as keeping it on the table
        needs; or by value alone (risk_fallback_order "value"). Where none meets it, the
        least likely to drop.
        Returns (candidate, action (NU,), its samples (Q, nstate), info: drop_share,
        fallback_scale)."""
        q, off_table = samples.shape[1], -self.world.scene.safe_margin
        options = [(float(values[i]), i, 1.0, first[i], samples[i]) for i in range(len(first))]
        for scale in self.FALLBACK_SCALES:
            slowed = first.copy()
            slowed[:, :3] *= scale
            costs, drawn = self._sample_first(state, slowed, q)
            options += [(float(costs[i].mean() + rest[i]), i, scale, slowed[i], drawn[i])
                        for i in range(len(first))]
        judged, at_least = [], self.cfg.risk_fallback_samples
        by_value = self.cfg.risk_fallback_order == "value"
        order = sorted(options, key=lambda o: (o[0],) if by_value else (-o[2], o[0]))
        for value, i, scale, action, drawn in order:
            share = self._judged_share(state, action, drawn, off_table, at_least)
            if share <= self.cfg.risk_unsafe_share:
                return i, action.copy(), drawn, {"drop_share": share, "fallback_scale": scale}
            judged.append((share, value, i, scale, action, drawn))
        share, _, i, scale, action, drawn = min(judged, key=lambda j: j[:2])
        return i, action.copy(), drawn, {"drop_share": share, "fallback_scale": scale}

    def reevaluate(self, decision: Decision, state: np.ndarray) -> Decision:
        """The prepared candidates judged again from the observed state: their whole
        sequences deterministically (the values), their first actions with the Q samples;
        only the `lookahead_reevaluate_top` of least prepared value first, if set."""
        state = np.asarray(state, dtype=float)
        top, opt = self.cfg.lookahead_reevaluate_top, decision.candidates
        if 0 < top < len(opt.lengths):
            best = np.argsort(decision.values, kind="stable")[:top]
            chosen = self._choose(state, self.optimizer.reevaluate(state, opt.take(best)),
                                  may_fall_back=False)
            if chosen is not None:
                return chosen
        return self._choose(state, self.optimizer.reevaluate(state, opt))


class UAMPC(TAMPC):
    """Uncertainty-aware MPC: TAMPC with n_min = n_max (slow candidates only). The chance
    constraint applies to it as to TAMPC; the paper's UAMPC is risk_unsafe_share=1."""

    name = "uampc"

    def __init__(self, world: World, cfg: PlannerConfig, b: float,
                 rng: np.random.Generator, rollouts: Rollouts | None = None) -> None:
        super().__init__(world, cfg.replace(n_min=cfg.n_max), b, rng, rollouts)


class MPC(Planner):
    """Standard MPC: one quasi-static sequence, optimized deterministically, warm-started
    with the rest of the previous one (plus a repeat of its last action); no evaluation
    under uncertainty. Its actions stay slow (at most mpc_max_speed), and with mpc_fresh
    a fresh quasi-static sequence is optimized beside the warm start, the cheaper kept."""

    name = "mpc"

    def __init__(self, world: World, cfg: PlannerConfig, b: float,
                 rng: np.random.Generator, rollouts: Rollouts | None = None) -> None:
        if cfg.mpc_max_speed > 0:
            cfg = cfg.replace(max_linear_speed=min(cfg.max_linear_speed, cfg.mpc_max_speed))
        super().__init__(world, cfg, b, rng, rollouts)

    def _decide(self, state: np.ndarray) -> Decision:
        cfg = self.cfg
        fresh = quasi_static_sequence(self.world, state, cfg.mpc_speed, cfg.mpc_horizon, cfg.dt,
                                      self.task.path(self.world, state))
        if self._warm is not None and len(self._warm) > 0:
            warm = np.concatenate([self._warm, self._warm[-1:]])[: len(fresh)]
            seqs = [warm, fresh] if cfg.mpc_fresh else [warm]
        else:
            seqs = [fresh]
        opt = self.optimizer.optimize(state, seqs, self.rng)
        best = int(np.argmin(opt.per_action.sum(axis=1)))
        n = int(opt.lengths[best])
        self._warm = opt.controls[best, 1:n].copy()
        return Decision(opt.controls[best, 0].copy(), opt.costs[best: best + 1], 0,
                        _row(opt, best), np.empty((1, 0, len(state))), 0.0,
                        {"iterations": opt.iterations})


def _row(opt: Optimized, i: int) -> Optimized:
    """The optimized candidate i alone, as a one-row Optimized."""
    k = slice(i, i + 1)
    return Optimized(opt.controls[k], opt.lengths[k], opt.per_action[k], opt.values[k],
                     opt.boundaries[k], opt.settled[k], opt.iterations,
                     {name: v[k] for name, v in opt.terms.items()})


def make_planner(name: str, world: World, cfg: PlannerConfig, b: float,
                 rng: np.random.Generator, rollouts: Rollouts | None = None) -> Planner:
    """Planner by name: tampc, uampc or mpc, in this process (`remote.make_policy` heeds
    cfg.planner_process). Raises ValueError for an unknown name."""
    check_name(name)
    classes = {"tampc": TAMPC, "uampc": UAMPC, "mpc": MPC}
    return classes[name](world, cfg, b, rng, rollouts)


def check_name(name: str) -> None:
    """Raise ValueError naming the known planners unless `name` is one of them."""
    if name not in PLANNERS:
        raise ValueError(f"unknown planner {name!r}; known: {', '.join(PLANNERS)}")


__all__ = ["Decision", "MPC", "NU", "PLANNERS", "TAMPC", "UAMPC", "make_planner"]
