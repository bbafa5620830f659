"""Per-action log of TAMPC episodes: what the chosen candidate's Q samples predicted, and
what happened. One JSON line per action (and one per episode, with "episode": true).

    .venv/bin/python results/risk/diagnosis/actions.py push-high medium 0-39 [NAME=VALUE ...]

Per action: speed (m/s), the object's xy before and after (m), its distance to the
nearest table edge after (m), the samples' mean and std of xy, the outcome in the
samples' standard deviations (z) and its rank among them (pit, 0-1), how many samples
ended outside the safe zone (unsafe) or off the table (off), the chosen share the chance
constraint saw, the repair and the chosen value."""

from __future__ import annotations

import json
import sys

import numpy as np
import yaml

from tamp_planner.config import parse_uncertainty
from tamp_planner.episode import run_episode
from tamp_planner.scenarios import make_scene
from tamp_planner.task import config_of
from tamp_planner.world import World


def seeds(text: str) -> list[int]:
    """'0-39' or '3,5,8' -> the seeds."""
    if "-" in text:
        lo, hi = text.split("-")
        return list(range(int(lo), int(hi) + 1))
    return [int(s) for s in text.split(",")]


def edge(scene, xy: np.ndarray) -> np.ndarray:
    """Distance (m) of points (..., 2) to the nearest edge of the table's bounding box."""
    x0, x1, y0, y1 = scene.table.bounds()
    return np.minimum.reduce([xy[..., 0] - x0, x1 - xy[..., 0], xy[..., 1] - y0, y1 - xy[..., 1]])


def episode(scenario: str, level: str, seed: int, overrides: dict[str, object]) -> None:
    """Run one episode and print its actions' lines and its own."""
    scene = make_scene(scenario, seed)
    cfg = config_of(scene, **overrides)
    world = World(scene, cfg.physics)
    before = [world.object_positions(world.get_state())[0, :2]]

    def on_action(i: int, d, after: np.ndarray) -> None:
        pos = world.object_positions(d.samples[d.chosen])[:, 0]
        xy = world.object_positions(after)[0, :2]
        mean, std = pos[:, :2].mean(0), np.maximum(pos[:, :2].std(0), 1e-6)
        off = scene.table.distance_outside(pos[:, :2]) > 0
        unsafe = scene.table.distance_outside(pos[:, :2], scene.safe_margin) > 0
        print(json.dumps({
            "seed": seed, "i": i, "speed": round(d.speed, 3),
            "xy0": np.round(before[0], 3).tolist(), "xy1": np.round(xy, 3).tolist(),
            "edge_after": round(float(edge(scene, xy)), 3),
            "samples_mean": np.round(mean, 3).tolist(),
            "samples_std": np.round(std, 3).tolist(),
            "z": np.round((xy - mean) / std, 2).tolist(),
            "pit": [float((pos[:, k] < xy[k]).mean()) for k in (0, 1)],
            "unsafe": int(unsafe.sum()), "off": int(off.sum()),
            "share": d.info.get("unsafe_share"), "repair": d.info.get("repair"),
            "value": round(float(d.values[d.chosen]), 2)}))
        before[0] = xy

    r = run_episode(scene, "tampc", parse_uncertainty(level), seed, cfg, on_action=on_action)
    print(json.dumps({"episode": True, "seed": seed, "success": r.success,
                      "failure": r.failure, "n_actions": r.n_actions}), flush=True)


def main() -> None:
    # NAME=VALUE as `tamp episode --set` reads them: the value is YAML (1.0, false, ...)
    overrides = {k: yaml.safe_load(v) for k, v in (kv.split("=", 1) for kv in sys.argv[4:])}
    for seed in seeds(sys.argv[3]):
        episode(sys.argv[1], sys.argv[2], seed, overrides)


if __name__ == "__main__":
    main()
