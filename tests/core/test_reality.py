"""Realities: an execution world the planner does not know, drawn per episode, validated."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from tamp_planner.episode import Executor, run_episode
from tamp_planner.reality import PRESETS, Reality, RealityError, draw, load_reality
from tamp_planner.scenarios import make_scene
from tamp_planner.streams import episode_streams
from tamp_planner.task import config_of


def test_presets_and_files_load_and_bad_fields_are_named(tmp_path) -> None:
    assert load_reality("exact").exact and not load_reality("lab").exact
    assert load_reality("lab").b == 0.1 and load_reality("mild").b is None
    good = tmp_path / "cell.yaml"
    good.write_text("friction_scale: [0.8, 1.2]\nb: 0.05\nmocap_latency_s: 0.01\n")
    r = load_reality(good)
    assert r.name == "cell" and r.friction_scale == (0.8, 1.2) and r.b == 0.05
    for text, field in [("friction_scale: [1.2, 0.8]\n", "friction_scale"),
                        ("mass_scale: 3\n", "mass_scale"), ("b: -1\n", "b"),
                        ("mocap_noise_m: .nan\n", "mocap_noise_m"), ("warp: 1\n", "warp"),
                        ("b: [\n", "not valid YAML"), ("- 1\n", "reality")]:
        bad = tmp_path / "bad.yaml"
        bad.write_text(text)
        with pytest.raises(RealityError, match=field):
            load_reality(bad)
    with pytest.raises(RealityError, match="unknown preset"):
        load_reality("moon")
    (tmp_path / "bytes.yaml").write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(RealityError, match="UTF-8"):
        load_reality(tmp_path / "bytes.yaml")


def test_each_episode_draws_its_own_cell_from_its_seed() -> None:
    scene = make_scene("push-high", 1)
    physics = config_of(scene).physics
    lab = PRESETS["lab"]
    a = draw(lab, scene, physics, 0.075, episode_streams(5).cell)
    again = draw(lab, scene, physics, 0.075, episode_streams(5).cell)
    other = draw(lab, scene, physics, 0.075, episode_streams(6).cell)
    assert a.draws == again.draws and a.draws != other.draws
    obj, true = scene.objects[0], a.scene.objects[0]
    assert 0.67 * obj.friction <= true.friction <= 1.33 * obj.friction
    assert all(abs(s - t) <= 0.003 + 1e-12 for s, t in zip(obj.size, true.size, strict=True))
    assert np.hypot(*a.com_offsets[0]) <= 0.01 and a.b == 0.1
    exact = draw(PRESETS["exact"], scene, physics, 0.075, episode_streams(5).cell)
    assert exact.scene is scene and exact.physics == physics and exact.b == 0.075


def test_the_exact_reality_is_todays_episode_and_lab_is_not() -> None:
    scene = make_scene("push-high", 1)
    keys = ("success", "failure", "n_actions", "action_speeds", "execution_time_s",
            "final_goal_distance_m")
    plain = run_episode(scene, "tampc", 0.075, 1).to_dict()
    exact = run_episode(scene, "tampc", 0.075, 1, reality=load_reality("exact")).to_dict()
    assert {k: plain[k] for k in keys} == {k: exact[k] for k in keys}
    assert exact["reality"] == "exact"
    lab = run_episode(scene, "tampc", 0.075, 1, reality=load_reality("lab"),
                      time_limit_s=10.0).to_dict()
    assert lab["reality"] == "lab" and lab["action_speeds"] != plain["action_speeds"]


def test_motion_capture_noise_and_latencies_reach_the_observation_and_the_clock() -> None:
    scene = make_scene("push-low", 1)
    cfg = config_of(scene)
    noisy = Reality("noisy", mocap_noise_m=0.002, mocap_latency_s=0.02,
                    command_latency_s=0.04)
    cell = draw(noisy, scene, cfg.physics, 0.0, np.random.default_rng(0))
    ex = Executor(scene, cfg, 0.0, np.random.default_rng(0), cell, np.random.default_rng(1))
    seen = ex.world.object_poses(ex.observe().state)[0]
    true = ex.world.object_poses(ex.state)[0]
    assert 0 < np.hypot(*(seen - true)[:2]) < 0.02 and seen[2] == true[2]
    seconds = ex.execute(np.zeros(4))
    plain = Executor(scene, cfg, 0.0, np.random.default_rng(0))
    assert seconds == pytest.approx(plain.execute(np.zeros(4)) + 0.06)
    ex.close()
    plain.close()


def test_a_centre_of_mass_offset_moves_the_mass_not_the_shape() -> None:
    from tamp_planner.world import World

    scene = make_scene("push-low", 1)
    world = World(scene, com_offsets=((0.01, -0.005),))
    body = world.model.body(scene.objects[0].name)
    assert np.allclose(world.model.body_ipos[body.id][:2], [0.01, -0.005])
    assert world.model.body_mass[body.id] == pytest.approx(scene.objects[0].mass)
    assert np.allclose(world.object_poses(world.get_state())[0],
                       World(scene).object_poses(World(scene).get_state())[0])
    assert dataclasses.replace(PRESETS["lab"], name="exact") != Reality()
