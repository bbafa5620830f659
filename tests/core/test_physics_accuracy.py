"""The physics step is chosen by planning error: where the target ends up after a candidate
push at the configured step, against a 1 ms reference (deterministic rollouts)."""

from __future__ import annotations

import numpy as np
import pytest

from tamp_planner.actions import get_action_sequences
from tamp_planner.config import PhysicsConfig
from tamp_planner.rollout import Rollouts
from tamp_planner.scenarios import make_scene
from tamp_planner.task import config_of
from tamp_planner.world import World

REFERENCE_STEP = 0.001  #: s


def target_end(task: str, seed: int, candidate: int, timestep: float) -> np.ndarray:
    """The target's resting [x, y] (m) after candidate `candidate` of the first decision
    and t_rest, simulated with physics step `timestep` (s)."""
    base = config_of(make_scene(task, seed))
    cfg = base.replace(physics=PhysicsConfig(**{**vars(base.physics), "timestep": timestep}))
    world = World(make_scene(task, seed), cfg.physics)
    x0 = world.get_state()
    seq = get_action_sequences(world, x0, cfg.n_min, cfg.n_max, cfg.n_candidates, cfg.dt,
                               world.task.path(world, x0))
    u = seq[candidate]
    pool = Rollouts(world, 1)
    try:
        _, settled = pool.sequences(x0, u[None], np.array([len(u)]), cfg.steps_per_action,
                                    cfg.settle_steps)
    finally:
        pool.close()
    return world.object_positions(settled[0])[world.target_index, :2]


def errors(task: str, timestep: float, seeds: range, candidates=(1, 3)) -> np.ndarray:
    """Target end-position errors (m) against the 1 ms reference, one per (seed, candidate)."""
    return np.array([np.linalg.norm(target_end(task, s, k, timestep)
                                    - target_end(task, s, k, REFERENCE_STEP))
                     for s in seeds for k in candidates])


@pytest.mark.parametrize("task", ["push-low", "push-high"])
def test_push_planning_error_of_the_default_step_is_bounded(task: str) -> None:
    step = config_of("push").physics.timestep
    err = errors(task, step, range(5))
    # measured at 5 ms: median 2-5 mm, worst 15 mm (a fast push's spin), on 0.04-0.15 m goals
    assert np.median(err) < 0.008 and err.max() < 0.025, err


def test_clutter_step_errs_about_as_much_as_half_of_it() -> None:
    """Clutter's 10 ms step: many contacts make outcomes chaotic at any step, so the bound
    is relative: the 10 ms median error is within 1.5x that of 5 ms, plus 5 mm."""
    step = config_of("clutter").physics.timestep
    coarse, fine = errors("clutter", step, range(4)), errors("clutter", step / 2, range(4))
    assert np.median(coarse) <= 1.5 * np.median(fine) + 0.005, (coarse, fine)
