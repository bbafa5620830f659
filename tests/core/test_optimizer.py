"""Alg. 3-4: the stochastic trajectory optimizer lowers the cost and obeys its stops."""

from __future__ import annotations

import numpy as np

from tamp_planner.actions import straight_line
from tamp_planner.config import PlannerConfig
from tamp_planner.optimizer import TrajectoryOptimizer, pad
from tamp_planner.rollout import Rollouts
from tamp_planner.world import World


def _line(world: World, x0: np.ndarray, n: int, dt: float) -> np.ndarray:
    return straight_line(world, x0, n, dt, world.task.path(world, x0))


def _rotated(u: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    out = u.copy()
    out[:, 0], out[:, 1] = c * u[:, 0] - s * u[:, 1], s * u[:, 0] + c * u[:, 1]
    return out


def _initial_cost(opt: TrajectoryOptimizer, x0: np.ndarray, seqs: list[np.ndarray]) -> np.ndarray:
    controls, lengths = pad(seqs)
    return opt.evaluate(x0, controls, lengths)[0].total


def test_optimizer_lowers_the_cost_of_a_badly_aimed_push(push_high_world: World) -> None:
    for update in ("greedy", "mppi"):
        cfg = PlannerConfig(update=update, i_max=8)
        pool = Rollouts(push_high_world)
        opt = TrajectoryOptimizer(push_high_world, pool, cfg)
        x0 = push_high_world.get_state()
        seqs = [_rotated(_line(push_high_world, x0, n, cfg.dt), 0.35) for n in (3, 6)]
        before = _initial_cost(opt, x0, seqs)
        result = opt.optimize(x0, seqs, np.random.default_rng(0))
        assert np.all(result.costs <= before)
        assert result.costs.sum() < 0.8 * before.sum(), update
        # the value function is the cost-to-go along each optimized trajectory
        np.testing.assert_allclose(result.values[:, 0], result.costs)
        np.testing.assert_allclose(result.values[:, 0] - result.values[:, 1],
                                   result.per_action[:, 0])
        pool.close()


def test_optimizer_stops_at_c_thresh_without_iterating(push_low_world: World) -> None:
    cfg = PlannerConfig(c_thresh=1e9)
    pool = Rollouts(push_low_world)
    opt = TrajectoryOptimizer(push_low_world, pool, cfg)
    x0 = push_low_world.get_state()
    before = pool.steps_simulated
    result = opt.optimize(x0, [_line(push_low_world, x0, 2, cfg.dt)],
                          np.random.default_rng(0))
    assert result.iterations == 0
    assert pool.steps_simulated - before == 2 * cfg.steps_per_action + cfg.settle_steps
    pool.close()


def test_same_rng_seed_gives_the_same_optimum(push_high_world: World, cfg: PlannerConfig) -> None:
    pool = Rollouts(push_high_world)
    opt = TrajectoryOptimizer(push_high_world, pool, cfg)
    x0 = push_high_world.get_state()
    seqs = [_rotated(_line(push_high_world, x0, 4, cfg.dt), 0.3)]
    a = opt.optimize(x0, seqs, np.random.default_rng(5))
    b = opt.optimize(x0, seqs, np.random.default_rng(5))
    np.testing.assert_array_equal(a.controls, b.controls)
    pool.close()
