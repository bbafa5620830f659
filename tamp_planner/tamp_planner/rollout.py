"""Batched rollouts with the stochastic dynamics of Eq. 1, 10 and 11.

Noise model (Eq. 10-11): at every physics step, Gaussian noise mu ~ N(0, beta(u)) is
added to the planar velocities of the robot (x, y, yaw, fingers) and of every object
(x, y, yaw), with beta(u) = b*||u||, u the robot's velocity command.

Readings made explicit here:

* ||u|| weighs the yaw rate by `PhysicsConfig.noise_yaw_radius` (the fingertips' speed),
  so that all four inputs are speeds in m/s.
* Variance rate. We read beta as the variance accrued per noise period tau
  (`PhysicsConfig.noise_period`), so one step of length h gets variance b*||u||*h/tau.
  The spread after a push is then independent of the physics timestep, and the variance
  accumulated over an action is proportional to the commanded path length
  (b*||u||*dt/tau): pushing farther means more uncertainty, as Sec. 2 argues.
* Impulse form. `mujoco.rollout` takes per-step controls, not per-step velocity edits, so
  the noise enters as a generalized force qfrc = M0*mu/h (M0 the diagonal joint inertia,
  `dof_M0`). For an unconstrained dof this gives exactly the velocity change mu within
  the step, also under the implicit integrator with velocity actuators: perturbing qvel
  by mu before a step and applying M*mu/h during it both change the next velocity by
  mu*M/(M + h*kv). tests/core/test_rollout.py checks this equivalence on a free body.
* Reach (`PhysicsConfig.noise_reach`, clutter only). Objects get the noise only at steps
  where the gripper's centre is within the reach of them, judged on the commanded path
  and the objects' start positions; objects out of reach stay put as real ones do.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Callable
from typing import NamedTuple

import mujoco
import numpy as np

from .team import Chunk, Team
from .world import NU, STATE_SPEC, World

_CONTROL_SPEC = mujoco.mjtState.mjSTATE_CTRL.value
_NOISY_SPEC = _CONTROL_SPEC | mujoco.mjtState.mjSTATE_QFRC_APPLIED.value


def object_noise_dofs(world: World) -> np.ndarray:
    """(D, 3) the dofs of each object that receive velocity noise: x, y and yaw."""
    return world.index.obj_dof[:, None] + np.array([0, 1, 5])[None, :]


def noise_dofs(world: World) -> np.ndarray:
    """Dof indices that receive velocity noise: the gripper's 4 and each object's x, y, yaw."""
    return np.concatenate([world.index.grip_dof, object_noise_dofs(world).ravel()])


def noise_force_scale(world: World) -> np.ndarray:
    """(nv,) force per unit normal sample and per sqrt(b*||u||): M0/sqrt(h*tau), 0 elsewhere."""
    scale = np.zeros(world.model.nv)
    dofs = noise_dofs(world)
    h, tau = world.model.opt.timestep, world.physics.noise_period
    scale[dofs] = world.model.dof_M0[dofs] / np.sqrt(h * tau)
    return scale


def command_speed(ctrl: np.ndarray, yaw_radius: float = 0.075) -> np.ndarray:
    """||u|| (m/s) of commands (..., NU), the yaw rate counted at radius yaw_radius (m)."""
    weights = np.array([1.0, 1.0, yaw_radius, 1.0])
    return np.linalg.norm(ctrl * weights, axis=-1, keepdims=True)


def velocity_noise_force(scale: np.ndarray, ctrl: np.ndarray, b: float,
                         rng: np.random.Generator, yaw_radius: float = 0.075) -> np.ndarray:
    """Generalized forces (..., nv) equivalent to velocity noise N(0, b*||u||*h/tau) per step.

    scale: (nv,) from `noise_force_scale`; ctrl: (..., NU) per-step commands.
    """
    speed = command_speed(ctrl, yaw_radius)
    std = np.sqrt(b * speed) * scale
    return std * rng.standard_normal(ctrl.shape[:-1] + scale.shape)


def within_reach(world: World, gripper_xy: np.ndarray, object_xy: np.ndarray,
                 reach: float) -> np.ndarray:
    """(..., D) which objects at (..., D, 2) are within `reach` (m, plus their footprint
    radius) of the gripper's centre at (..., 2)."""
    dist = np.linalg.norm(gripper_xy[..., None, :] - object_xy, axis=-1)
    return dist < reach + world.footprint_radius


def reach_mask(world: World, x0: np.ndarray, ctrl: np.ndarray, reach: float) -> np.ndarray:
    """(B, T, D) `within_reach` at each step, the gripper's path integrated from the
    commands and the objects where they start. x0: (B, nstate); ctrl: (B, T, NU)."""
    h = world.model.opt.timestep
    path = world.gripper_pose(x0)[:, None, :2] + np.cumsum(ctrl[..., :2], axis=1) * h
    return within_reach(world, path, world.object_positions(x0)[:, None, :, :2], reach)


def gate_object_noise(world: World, force: np.ndarray, near: np.ndarray) -> np.ndarray:
    """Zero the noise forces (..., nv) on the dofs of objects not `near` (..., D)."""
    force[..., object_noise_dofs(world)] *= near[..., None]
    return force


def per_step(controls: np.ndarray, steps_per_action: int, extra_steps: int) -> np.ndarray:
    """Hold each action for steps_per_action steps, then append extra zero-command steps.

    controls: (B, n, NU) -> (B, n*steps_per_action + extra_steps, NU).
    """
    held = np.repeat(controls, steps_per_action, axis=1)
    if extra_steps:
        pad = np.zeros((controls.shape[0], extra_steps, controls.shape[2]))
        held = np.concatenate([held, pad], axis=1)
    return held


class _Batch(NamedTuple):
    """Rows of one length: inputs (B, T, ncontrol) hold the commands, and the noise forces
    once `noise(i, j)` has drawn those of rows i:j; out (B, T, nstate) the states."""

    x0: np.ndarray
    inputs: np.ndarray
    spec: int
    out: np.ndarray
    noise: Callable[[int, int], None] | None


class Rollouts:
    """Runs many open-loop control sequences at once on a persistent `Team` of threads."""

    #: a batch of B rows is split into about this many chunks per thread, for balance
    CHUNKS_PER_THREAD = 4

    def __init__(self, world: World, nthread: int | None = None,
                 gripper_noise: bool = True) -> None:
        """gripper_noise=False: Eq. 11's noise on the objects only (`tamp calibrate`, which
        replays the gripper's recorded motion: its noise is already in it)."""
        self.world = world
        self.nthread = max(1, nthread if nthread is not None else (os.cpu_count() or 1))
        self._team = Team(world.model, self.nthread)
        self._scale = noise_force_scale(world)
        if not gripper_noise:
            self._scale[world.index.grip_dof] = 0.0
        self.steps_simulated = 0  #: running count of physics steps, for benchmarks
        #: when a list, every batch's (x0, per-step inputs, control_spec) is appended
        #: (benchmarks replay them through bare `mujoco.rollout`)
        self.calls: list[tuple[np.ndarray, np.ndarray, int]] | None = None

    def close(self) -> None:
        """Stop the threads."""
        self._team.close()

    def run(self, x0: np.ndarray, ctrl: np.ndarray, b: float = 0.0,
            rng: np.random.Generator | None = None) -> np.ndarray:
        """Roll out per-step commands from initial states.

        x0: (nstate,) or (B, nstate) FULLPHYSICS states; ctrl: (B, T, NU) commands per step;
        b: noise slope (0 = deterministic, else `rng` is required).
        Returns (B, T, nstate): the state after every step.
        """
        batch = self._batch(x0, ctrl, b, rng)
        self._run([batch])
        return batch.out

    def _batch(self, x0: np.ndarray, ctrl: np.ndarray, b: float,
               rng: np.random.Generator | None) -> _Batch:
        """One batch of equal-length rows, its noise forces not drawn yet."""
        ctrl = np.ascontiguousarray(ctrl, dtype=float)
        batch, steps, nu = ctrl.shape
        if nu != NU:
            raise ValueError(f"controls must have {NU} columns, got {nu}")
        x0 = np.ascontiguousarray(np.broadcast_to(x0, (batch, self.world.index.nstate)))
        out = np.empty((batch, steps, self.world.index.nstate))
        if b <= 0.0:
            return _Batch(x0, ctrl, _CONTROL_SPEC, out, None)
        if rng is None:
            raise ValueError("a noisy rollout (b > 0) needs an rng")
        inputs = np.empty((batch, steps, NU + self.world.model.nv))
        inputs[..., :NU] = ctrl
        world, reach = self.world, self.world.physics.noise_reach

        def noise(i: int, j: int) -> None:
            force = velocity_noise_force(self._scale, ctrl[i:j], b, rng,
                                         world.physics.noise_yaw_radius)
            if reach is not None:
                force = gate_object_noise(world, force,
                                          reach_mask(world, x0[i:j], ctrl[i:j], reach))
            inputs[i:j, :, NU:] = force

        return _Batch(x0, inputs, _NOISY_SPEC, out, noise)

    def _run(self, batches: list[_Batch]) -> None:
        """Run the batches on the team, the largest first, each split into row chunks.

        Noise is drawn chunk by chunk, in row order, as the team takes the chunks: the
        same numbers as one draw for the whole batch, while other chunks already run.
        """
        chunks = []
        for batch in sorted(batches, key=lambda c: -c.inputs.shape[0] * c.inputs.shape[1]):
            x0, inputs, spec, out, noise = batch
            if not inputs.size:
                continue
            self.steps_simulated += inputs.shape[0] * inputs.shape[1]
            # chunks of sizes differing by at most one row, so that they even out
            cuts = np.linspace(0, len(x0), min(len(x0), self.nthread * self.CHUNKS_PER_THREAD)
                               + 1).round().astype(int)
            chunks += [Chunk(x0[i:j], inputs[i:j], spec, out[i:j],
                             None if noise is None else functools.partial(noise, i, j))
                       for i, j in zip(cuts[:-1], cuts[1:], strict=True)]
        self._team.run(chunks)
        if self.calls is not None:
            self.calls += [(c.x0, c.inputs, c.spec) for c in batches if c.inputs.size]

    def sequences(self, x0: np.ndarray, controls: np.ndarray, lengths: np.ndarray,
                  steps_per_action: int, settle_steps: int, b: float = 0.0,
                  rng: np.random.Generator | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Roll out action sequences of different lengths, each followed by settling.

        controls: (B, n, NU) actions held steps_per_action steps each, rows past their own
        length are ignored; lengths: (B,) actions per sequence.
        Returns (boundaries, settled): boundaries (B, n+1, nstate) is x_0..x_n at action
        ends (entries past a row's length repeat its last action end), settled (B, nstate)
        is the state settle_steps after the row's last action.

        Rows of one length form one batch that runs only as many steps as they need, and
        all the batches go to the team at once. With noise, the forces are drawn batch by
        batch, the largest first (rows x steps; ties in order of length, longest first).
        """
        controls = np.asarray(controls, dtype=float)
        lengths = np.asarray(lengths, dtype=int)
        batch, n = controls.shape[:2]
        x0 = np.broadcast_to(x0, (batch, self.world.index.nstate))
        kinds = [int(k) for k in np.unique(lengths)[::-1]]  # the lengths, longest first
        groups = [np.flatnonzero(lengths == k) for k in kinds]
        batches = [self._batch(x0[rows], per_step(controls[rows, :k], steps_per_action,
                                                  settle_steps), b, rng)
                   for rows, k in zip(groups, kinds, strict=True)]
        self._run(batches)
        boundaries = np.empty((batch, n + 1, x0.shape[1]))
        settled = np.empty((batch, x0.shape[1]))
        for rows, k, states in zip(groups, kinds, (c.out for c in batches), strict=True):
            ends = np.arange(1, k + 1) * steps_per_action - 1
            boundaries[rows, 0] = x0[rows]
            boundaries[rows, 1: k + 1] = states[:, ends]
            boundaries[rows, k + 1:] = states[:, ends[-1:]] if k else x0[rows, None]
            settled[rows] = states[:, -1] if settle_steps or k else x0[rows]
        return boundaries, settled


def step_world(world: World, ctrl: np.ndarray, b: float, rng: np.random.Generator,
               nsteps: int, scale: np.ndarray | None = None) -> None:
    """Advance the world's own MjData nsteps with a constant command and velocity noise.

    The execution-side twin of `Rollouts.run` for one world (the sim bridge's real-time
    loop, and tests); ctrl: (NU,).
    """
    scale = noise_force_scale(world) if scale is None else scale
    m, d = world.model, world.data
    d.ctrl[:] = ctrl
    reach = world.physics.noise_reach
    for _ in range(nsteps):
        if b:
            force = velocity_noise_force(scale, np.asarray(ctrl), b, rng,
                                         world.physics.noise_yaw_radius)
            if reach is not None:
                now = world.get_state()
                near = within_reach(world, world.gripper_pose(now)[:2],
                                    world.object_positions(now)[:, :2], reach)
                force = gate_object_noise(world, force, near)
            d.qfrc_applied[:] = force
        else:
            d.qfrc_applied[:] = 0.0
        mujoco.mj_step(m, d)
    d.qfrc_applied[:] = 0.0


__all__ = ["Rollouts", "command_speed", "gate_object_noise", "noise_dofs",
           "noise_force_scale", "object_noise_dofs", "per_step", "reach_mask", "step_world",
           "velocity_noise_force", "within_reach", "STATE_SPEC"]
