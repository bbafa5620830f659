"""Alg. 3-4: stochastic trajectory optimization, batched over all candidates at once.

Each iteration rolls out K noisy variations of every still-active candidate in one
batched call, updates each candidate greedily (Eq. 8) or by MPPI weighting (Eq. 9), and
keeps the update only if it is cheaper. A candidate stops once its avoidable cost (total
minus the fixed n*k_act) is below C_thresh, or after I_max iterations. The value
function along each optimized trajectory is the cost-to-go V[j] = sum_{h>=j} C[h].
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import PlannerConfig
from .cost import Costs, trajectory_costs
from .rollout import Rollouts
from .world import World


@dataclass
class Optimized:
    """N optimized candidates, padded to n = max length.

    controls: (N, n, NU); lengths: (N,); per_action: (N, n) C*; values: (N, n) V~ with
    values[:, 0] the cost-to-go from x_0; boundaries: (N, n+1, nstate) the deterministic
    trajectories; settled: (N, nstate) each after its last action and t_rest; iterations:
    optimizer iterations run; terms: the named cost terms of C*; costs: (N,) Sum(C*).
    """

    controls: np.ndarray
    lengths: np.ndarray
    per_action: np.ndarray
    values: np.ndarray
    boundaries: np.ndarray
    settled: np.ndarray
    iterations: int
    terms: dict[str, np.ndarray]

    def take(self, idx: np.ndarray) -> Optimized:
        """The candidates at indices idx (K,), in that order (the padding kept)."""
        return Optimized(self.controls[idx], self.lengths[idx], self.per_action[idx],
                         self.values[idx], self.boundaries[idx], self.settled[idx],
                         self.iterations, {k: v[idx] for k, v in self.terms.items()})

    @property
    def costs(self) -> np.ndarray:
        """(N,) total cost of each optimized candidate."""
        return self.per_action.sum(axis=1)


def pad(sequences: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Stack (n_i, NU) sequences into (N, max n_i, NU) with zeros, and their lengths (N,)."""
    lengths = np.array([len(s) for s in sequences], dtype=int)
    out = np.zeros((len(sequences), int(lengths.max()), sequences[0].shape[1]))
    for i, s in enumerate(sequences):
        out[i, : len(s)] = s
    return out, lengths


def cost_to_go(per_action: np.ndarray) -> np.ndarray:
    """V[:, j] = sum over h >= j of C[:, h], from per-action costs (N, n) -> (N, n)."""
    return np.flip(np.cumsum(np.flip(per_action, axis=1), axis=1), axis=1)


def sampling_std(controls: np.ndarray, lengths: np.ndarray, cfg: PlannerConfig,
                 finger: bool) -> np.ndarray:
    """(N, NU) std of the control variation nu, scaled by each candidate's mean speed."""
    n = controls.shape[1]
    valid = (np.arange(n)[None, :] < lengths[:, None])[..., None]
    speed = np.linalg.norm(controls[..., :2], axis=-1, keepdims=True)
    mean_speed = (speed * valid).sum(axis=1) / lengths[:, None]
    lin = np.maximum(cfg.nu_linear_rel * mean_speed[:, 0], cfg.nu_linear_min)
    std = np.zeros((controls.shape[0], controls.shape[2]))
    std[:, 0] = std[:, 1] = lin
    std[:, 2] = cfg.nu_yaw
    std[:, 3] = cfg.nu_finger if finger else 0.0
    return std


def clip_controls(u: np.ndarray, cfg: PlannerConfig) -> np.ndarray:
    """Scale linear velocities down to max_linear_speed and clip yaw and finger rates."""
    u = np.array(u, dtype=float)
    speed = np.linalg.norm(u[..., :2], axis=-1, keepdims=True)
    u[..., :2] *= np.minimum(1.0, cfg.max_linear_speed / np.maximum(speed, 1e-12))
    u[..., 2] = np.clip(u[..., 2], -cfg.max_yaw_rate, cfg.max_yaw_rate)
    u[..., 3] = np.clip(u[..., 3], -cfg.max_finger_speed, cfg.max_finger_speed)
    return u


class TrajectoryOptimizer:
    """Alg. 3 over a batch of candidates, on a planning world and its rollout pool."""

    def __init__(self, world: World, rollouts: Rollouts, cfg: PlannerConfig) -> None:
        self.world, self.rollouts, self.cfg = world, rollouts, cfg
        self.finger = world.task.samples_fingers

    def evaluate(self, x0: np.ndarray, controls: np.ndarray,
                 lengths: np.ndarray) -> tuple[Costs, np.ndarray, np.ndarray]:
        """TrajectoryRollout (Alg. 4) of B sequences: (costs, boundaries, settled)."""
        cfg = self.cfg
        settle = cfg.settle_steps if cfg.settle_before_terminal else 0
        bounds, settled = self.rollouts.sequences(x0, controls, lengths,
                                                  cfg.steps_per_action, settle)
        terminal = settled if cfg.settle_before_terminal else None
        costs = trajectory_costs(self.world, bounds, lengths, cfg.weights, terminal)
        return costs, bounds, settled

    def avoidable(self, totals: np.ndarray, lengths: np.ndarray) -> np.ndarray:
        """Cost the optimizer can still remove: Sum(C) minus the fixed n*k_act."""
        return totals - lengths * self.cfg.weights.k_act

    def reevaluate(self, x0: np.ndarray, opt: Optimized) -> Optimized:
        """Optimized candidates judged again, unchanged, from another start state x0
        (nstate,): their deterministic trajectories, costs and values from there."""
        costs, bounds, settled = self.evaluate(x0, opt.controls, opt.lengths)
        return Optimized(opt.controls, opt.lengths, costs.per_action,
                         cost_to_go(costs.per_action), bounds, settled, opt.iterations,
                         costs.terms)

    def optimize(self, x0: np.ndarray, sequences: list[np.ndarray],
                 rng: np.random.Generator) -> Optimized:
        """Optimize N candidate sequences from state x0 (nstate,)."""
        cfg = self.cfg
        controls, lengths = pad([clip_controls(s, cfg) for s in sequences])
        std = sampling_std(controls, lengths, cfg, self.finger)
        costs, bounds, settled = self.evaluate(x0, controls, lengths)
        per_action, terms = costs.per_action, costs.terms
        n = controls.shape[1]
        mask = (np.arange(n)[None, :] < lengths[:, None])[..., None]
        iterations = 0
        for iterations in range(1, cfg.i_max + 1):
            active = np.flatnonzero(self.avoidable(per_action.sum(1), lengths) > cfg.c_thresh)
            if active.size == 0:
                iterations -= 1
                break
            new_u, new_c, new_b, new_s = self._iterate(x0, controls[active], lengths[active],
                                                       std[active], mask[active], rng)
            better = new_c.per_action.sum(1) < per_action[active].sum(1)
            idx = active[better]
            controls[idx] = new_u[better]
            per_action[idx] = new_c.per_action[better]
            for k in terms:
                terms[k][idx] = new_c.terms[k][better]
            bounds[idx], settled[idx] = new_b[better], new_s[better]
        return Optimized(controls, lengths, per_action, cost_to_go(per_action), bounds,
                         settled, iterations, terms)

    def _iterate(self, x0: np.ndarray, controls: np.ndarray, lengths: np.ndarray,
                 std: np.ndarray, mask: np.ndarray, rng: np.random.Generator
                 ) -> tuple[np.ndarray, Costs, np.ndarray, np.ndarray]:
        """One iteration for A active candidates: K variations each, then the update."""
        cfg, k = self.cfg, self.cfg.k_samples
        a, n, nu = controls.shape
        noise = rng.standard_normal((a, k, n, nu)) * std[:, None, None, :] * mask[:, None]
        samples = clip_controls(controls[:, None] + noise, cfg)
        rep = np.repeat(lengths, k)
        c, b, s = self.evaluate(x0, samples.reshape(a * k, n, nu), rep)
        totals = c.total.reshape(a, k)
        if cfg.update == "greedy":
            best = np.argmin(totals, axis=1)
            pick = np.arange(a) * k + best
            sub = Costs(c.per_action[pick], {name: v[pick] for name, v in c.terms.items()})
            return samples[np.arange(a), best], sub, b[pick], s[pick]
        delta = samples - controls[:, None]
        per_t = c.per_action.reshape(a, k, n)
        weights = np.exp(-(per_t - per_t.min(axis=1, keepdims=True)) / cfg.mppi_lambda)
        weights /= weights.sum(axis=1, keepdims=True)
        updated = clip_controls(controls + (weights[..., None] * delta).sum(axis=1), cfg)
        updated *= mask
        c2, b2, s2 = self.evaluate(x0, updated, lengths)
        return updated, c2, b2, s2
