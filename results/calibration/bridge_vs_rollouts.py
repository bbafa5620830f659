"""One push, two ways of stepping the noise: the planner's batched rollouts
(`Rollouts.run`) and the sim bridge's one world stepped a physics step at a time
(`step_world`), 64 noisy outcomes each of a 0.15 m/s push on push-high seed 100000 at
b = 0.05; the RMS distance (mm) of the object's outcomes from the deterministic one.

Usage, from the repository root: .venv/bin/python results/calibration/bridge_vs_rollouts.py
"""

from __future__ import annotations

import numpy as np

from tamp_planner.rollout import Rollouts, noise_force_scale, per_step, step_world
from tamp_planner.scenarios import make_scene
from tamp_planner.task import config_of
from tamp_planner.world import World

B, K, SPEED = 0.05, 64, 0.15

if __name__ == "__main__":
    scene = make_scene("push-high", 100000)
    cfg = config_of(scene)
    pooled, stepped = World(scene, cfg.physics), World(scene, cfg.physics)
    pool = Rollouts(pooled, nthread=1)
    x0 = pooled.get_state()
    i = pooled.target_index
    aim = pooled.object_poses(x0)[i][:2] - pooled.gripper_pose(x0)[:2]
    action = np.zeros(4)
    action[:2] = SPEED * aim / np.linalg.norm(aim)
    ctrl = per_step(action[None, None], cfg.steps_per_action, cfg.settle_steps)[0]
    centre = pooled.object_positions(pool.run(x0, ctrl[None])[0, -1])[i, :2]
    noisy = pool.run(x0, np.broadcast_to(ctrl, (K, *ctrl.shape)), B, np.random.default_rng(1))
    by_pool = np.array([pooled.object_positions(s)[i, :2] for s in noisy[:, -1]])
    scale, by_step = noise_force_scale(stepped), []
    for k in range(K):
        stepped.set_state(x0)
        rng = np.random.default_rng(100 + k)
        for u in ctrl:
            step_world(stepped, u, B, rng, 1, scale)
        by_step.append(stepped.object_positions(stepped.get_state())[i, :2])
    for name, outcomes in (("rollouts", by_pool), ("step_world", np.array(by_step))):
        rms = 1000 * np.sqrt(((outcomes - centre) ** 2).sum(axis=1).mean())
        print(f"{name}: {rms:.1f} mm RMS about the deterministic outcome")
