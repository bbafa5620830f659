"""How often a straight push leaves the safe zone or the table, against its speed: a 0.5 s
push along +y from the start of push-high scenes, many samples each, at b = 0.075.

    .venv/bin/python results/risk/diagnosis/speed_risk.py 0 10   # tuning seeds 0-9
"""

from __future__ import annotations

import sys

import numpy as np

from tamp_planner.rollout import Rollouts
from tamp_planner.scenarios import make_scene
from tamp_planner.task import config_of
from tamp_planner.world import World

B, SAMPLES, SPEEDS = 0.075, 500, (0.1, 0.2, 0.3, 0.5, 0.7)


def main() -> None:
    shares: dict[float, list[tuple[float, float]]] = {v: [] for v in SPEEDS}
    for seed in range(int(sys.argv[1]), int(sys.argv[2])):
        scene = make_scene("push-high", seed)
        cfg = config_of(scene)
        world = World(scene, cfg.physics)
        x0, pool = world.get_state(), Rollouts(world)
        for v in SPEEDS:
            push = np.repeat(np.array([[[0.0, v, 0.0, 0.0]]]), SAMPLES, axis=0)
            _, settled = pool.sequences(x0, push, np.ones(SAMPLES, dtype=int),
                                        cfg.steps_per_action, cfg.settle_steps, B,
                                        np.random.default_rng(seed))
            xy = world.object_positions(settled)[:, 0, :2]
            unsafe = scene.table.distance_outside(xy, scene.safe_margin) > 0
            shares[v].append((float(unsafe.mean()),
                              float((scene.table.distance_outside(xy) > 0).mean())))
        pool.close()
    for v, rows in shares.items():
        a = np.array(rows)
        print(f"{v:.1f} m/s: outside the safe zone {100 * a[:, 0].mean():.2f}% "
              f"(max {100 * a[:, 0].max():.1f}%), off the table {100 * a[:, 1].mean():.2f}% "
              f"(max {100 * a[:, 1].max():.1f}%)")


if __name__ == "__main__":
    main()
