"""Batched rollouts and the stochastic dynamics of Eq. 1, 10, 11."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from tamp_planner.actions import straight_line
from tamp_planner.config import PlannerConfig
from tamp_planner.rollout import Rollouts, noise_dofs, noise_force_scale, velocity_noise_force
from tamp_planner.scenarios import make_scene
from tamp_planner.task import config_of
from tamp_planner.world import World


def test_batched_rollout_equals_a_serial_step_loop(push_low_world: World) -> None:
    w = push_low_world
    x0 = w.get_state()
    rng = np.random.default_rng(0)
    ctrl = np.zeros((3, 60, 4))
    ctrl[..., 1] = rng.uniform(0.1, 0.6, size=(3, 1))
    ctrl[..., 0] = rng.uniform(-0.1, 0.1, size=(3, 1))
    pool = Rollouts(w, nthread=2)
    states = pool.run(x0, ctrl)
    for i in range(3):
        w.set_state(x0)
        for t in range(60):
            w.data.ctrl[:] = ctrl[i, t]
            mujoco.mj_step(w.model, w.data)
        np.testing.assert_allclose(states[i, -1], w.get_state(), atol=1e-6)
    pool.close()


def test_noise_force_equals_velocity_noise_on_a_free_body(push_low_world: World) -> None:
    """The impulse form: applying M0*mu/h during a step == adding mu to qvel before it."""
    w = push_low_world
    w.model.opt.gravity[:] = 0.0
    x0 = w.with_poses(w.get_state(), objects=[[0.0, 0.0, 0.3]], gripper=[0.0, -0.28, 0.0])
    x0[w.index.qpos0 + w.index.obj_qpos[0] + 2] = 0.5  # float in the air, nothing touches
    steps, b = 80, 0.1
    ctrl = np.tile([0.0, 0.3, 0.0, 0.0], (1, steps, 1))
    scale = noise_force_scale(w)
    force = velocity_noise_force(scale, ctrl, b, np.random.default_rng(3))
    pool = Rollouts(w, nthread=1)
    noisy = pool.run(x0, ctrl, b, np.random.default_rng(3))[0, -1]
    h = w.model.opt.timestep
    dofs = noise_dofs(w)
    w.set_state(x0)
    for t in range(steps):
        w.data.ctrl[:] = ctrl[0, t]
        w.data.qvel[dofs] += force[0, t, dofs] * h / w.model.dof_M0[dofs]
        mujoco.mj_step(w.model, w.data)
    qv = slice(w.index.qvel0, w.index.qvel0 + w.model.nv)
    obj = w.index.obj_dof[0] + np.arange(6)
    np.testing.assert_allclose(noisy[qv][obj], w.data.qvel[obj], atol=1e-9)
    assert np.abs(w.data.qvel[obj]).max() > 1e-3  # the noise did something
    pool.close()


def _spread(world: World, n: int, b: float, cfg: PlannerConfig, samples: int = 40) -> float:
    """Std (m) of the target's resting position after one action of an n-action line."""
    x0 = world.get_state()
    u = straight_line(world, x0, n, cfg.dt, world.task.path(world, x0))[:1]
    pool = Rollouts(world)
    _, settled = pool.sequences(x0, np.repeat(u[None], samples, 0), np.ones(samples, int),
                                cfg.steps_per_action, cfg.settle_steps, b,
                                np.random.default_rng(11))
    pool.close()
    xy = world.object_positions(settled)[:, 0, :2]
    return float(np.linalg.norm(xy.std(axis=0)))


def test_spread_of_next_states_grows_with_speed_and_vanishes_without_noise(
        push_high_world: World, cfg: PlannerConfig) -> None:
    spreads = [_spread(push_high_world, n, 0.1, cfg) for n in (10, 4, 1)]  # slow -> fast
    assert spreads[0] < spreads[1] < spreads[2]
    assert spreads[2] > 5 * spreads[0]
    assert _spread(push_high_world, 1, 0.0, cfg) < 1e-9
    assert _spread(push_high_world, 1, 0.05, cfg) < _spread(push_high_world, 1, 0.1, cfg)


def test_no_noise_while_the_gripper_rests(push_low_world: World) -> None:
    scale = noise_force_scale(push_low_world)
    force = velocity_noise_force(scale, np.zeros((5, 4)), 0.1, np.random.default_rng(0))
    assert np.all(force == 0.0)


def _drift_far_from_everything(physics) -> np.ndarray:
    """(4, D) how far (m) each clutter-5 object moves under noise (b = 0.075) while the
    gripper sweeps 1 m sideways along y = -0.6, out of every object's reach."""
    world = World(make_scene("clutter", 5), physics)
    cfg = PlannerConfig(physics=physics)
    x0 = world.with_poses(world.get_state(), gripper=[0.0, -0.6, 0.0, 0.075])
    u = np.zeros((4, 10, 4))
    u[:, :, 0] = 0.2
    pool = Rollouts(world, 1)
    _, after = pool.sequences(x0, u, np.full(4, 10), cfg.steps_per_action, 0, 0.075,
                              np.random.default_rng(0))
    pool.close()
    return np.linalg.norm(world.object_positions(after)[:, :, :2]
                          - world.object_positions(x0)[:, :2], axis=-1)


def test_noise_reach_spares_objects_out_of_the_grippers_reach() -> None:
    import dataclasses


    physics = config_of("clutter").physics
    assert physics.noise_reach is not None
    assert _drift_far_from_everything(physics).max() < 1e-4
    literal = dataclasses.replace(physics, noise_reach=None)  # Eq. 11: every object, always
    assert np.median(_drift_far_from_everything(literal)) > 0.005


def test_reach_mask_follows_the_commanded_path() -> None:
    from tamp_planner.rollout import reach_mask

    world = World(make_scene("clutter", 5))
    x0 = world.with_poses(world.get_state(), gripper=[0.0, -0.6, 0.0, 0.075])
    target = np.array(world.scene.target.pose[:2])
    steps = 200
    ctrl = np.zeros((1, steps, 4))
    ctrl[0, :, :2] = (target - [0.0, -0.6]) / (steps * world.model.opt.timestep)
    near = reach_mask(world, x0[None], ctrl, 0.1)[0, :, world.target_index]
    assert not near[0] and near[-1]  # far at the start, in reach on arrival


def test_halving_tau_is_doubling_b_action_for_action() -> None:
    """Only b/tau enters the noise (variance b*||u||*h/tau a step), so the regime map needs
    no tau cells: tau halved at b is the same episode as tau at 2b, to rounding."""
    from tamp_planner.episode import run_episode

    scene = make_scene("push-high", 100008)  # MPC drops it at b = 0.2 after 6 slow pushes
    cfg = config_of(scene, nthread=1)
    half = config_of(scene, nthread=1, **{"physics.noise_period": cfg.physics.noise_period / 2})
    a = run_episode(scene, "mpc", 0.2, 100008, cfg)
    b = run_episode(scene, "mpc", 0.1, 100008, half)
    assert a.failure == b.failure == "dropped" and a.n_actions == b.n_actions
    np.testing.assert_allclose(b.action_speeds, a.action_speeds, rtol=1e-9)
    assert b.final_goal_distance_m == pytest.approx(a.final_goal_distance_m, abs=1e-9)
    c = run_episode(scene, "mpc", 0.2, 100008, half)  # tau halved at the same b: not the same
    assert (c.n_actions, c.final_goal_distance_m) != (a.n_actions, a.final_goal_distance_m)
