"""Snapshots with MuJoCo's offscreen renderer (EGL): an episode's strip, as in Fig. 1."""

from __future__ import annotations

import numpy as np
from PIL import Image

from tamp_planner.cli import main
from tamp_planner.render import HEIGHT, WIDTH, Snapshots
from tamp_planner.scenarios import make_scene
from tamp_planner.world import World


def test_episode_render_writes_captioned_snapshots_and_a_strip(tmp_path, capsys) -> None:
    code = main(["episode", "--scenario", "push-high", "--seed", "1", "--render", str(tmp_path)])
    assert code == 0
    names = sorted(p.name for p in tmp_path.glob("*.png"))
    assert "initial.png" in names and "final.png" in names and "strip.png" in names
    strip = Image.open(tmp_path / "strip.png")
    frames = len(names) - 1
    assert strip.size == (WIDTH * frames, strip.size[1])
    assert "snapshots:" in capsys.readouterr().err


def test_a_snapshot_shows_the_scene_and_changes_with_the_state(tmp_path) -> None:
    world = World(make_scene("push-low", 2))
    shots = Snapshots(world, tmp_path)
    x0 = world.get_state()
    moved = world.with_poses(x0, objects=[[0.3, 0.1, 0.0]])
    a = np.asarray(shots.image(x0, "a"))[:HEIGHT]
    b = np.asarray(shots.image(moved, "b"))[:HEIGHT]
    shots.close()
    assert a.std() > 10  # not a blank frame
    assert np.abs(a.astype(int) - b.astype(int)).mean() > 0.5  # the object moved in view
