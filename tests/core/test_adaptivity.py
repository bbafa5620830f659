"""The adaptivity measure: per-action margins and distances in the records, and the fit of
speed on margin at fixed remaining distance (`tamp_planner.adaptivity`)."""

from __future__ import annotations

import gzip
import json
import math
from pathlib import Path

import numpy as np
import pytest

from tamp_planner.adaptivity import action_table, fit, fits
from tamp_planner.cli import main
from tamp_planner.episode import EpisodeResult, action_geometry, run_episode
from tamp_planner.report import adaptivity_table
from tamp_planner.scenarios import make_scene
from tamp_planner.scene import Rect, Table
from tamp_planner.task import config_of
from tamp_planner.world import World

STRIP = Table((Rect((0.0, 0.0), (0.25, 0.6)),))  # push-high's: x in +-0.125, y in +-0.3


def test_the_margin_along_a_push_on_a_rectangle_is_the_hand_computed_distance() -> None:
    at = np.array([0.0, -0.2])
    assert STRIP.exit_distance(at, [0.0, 1.0]) == pytest.approx(0.5)  # to the far end
    assert STRIP.exit_distance(at, [0.0, -3.0]) == pytest.approx(0.1)  # any length
    assert STRIP.exit_distance(at, [1.0, 1.0]) == pytest.approx(0.125 * math.sqrt(2))
    assert STRIP.exit_distance(at, [0.0, 1.0], margin=0.05) == pytest.approx(0.45)
    assert STRIP.exit_distance(np.array([0.3, 0.0]), [0.0, 1.0]) == 0.0  # off the table


def test_the_margin_on_a_union_of_rectangles_chains_the_spans_the_ray_crosses() -> None:
    # the changing table: the wide part (y in +-0.3) and a strip from y = 0.2 to 0.7
    changing = Table((Rect((0.0, 0.0), (1.0, 0.6)), Rect((0.0, 0.45), (0.25, 0.5))))
    assert changing.exit_distance(np.array([0.0, -0.2]), [0.0, 1.0]) == pytest.approx(0.9)
    assert changing.exit_distance(np.array([0.3, -0.2]), [0.0, 1.0]) == pytest.approx(0.5)
    # the L: up the first arm, through the corner, to the top of the second arm
    ell = Table((Rect((0.0, 0.0), (0.25, 0.6)), Rect((0.3, 0.175), (0.85, 0.25))))
    assert ell.exit_distance(np.array([0.0, -0.2]), [0.0, 1.0]) == pytest.approx(0.5)
    assert ell.exit_distance(np.array([0.0, 0.2]), [1.0, 0.0]) == pytest.approx(0.725)
    touching = Table((Rect((0.0, 0.0), (1.0, 1.0)), Rect((0.0, 1.0), (1.0, 1.0))))
    assert touching.exit_distance(np.zeros(2), [0.0, 1.0]) == pytest.approx(1.5)
    apart = Table((Rect((0.0, 0.0), (1.0, 1.0)), Rect((0.0, 2.0), (1.0, 1.0))))
    assert apart.exit_distance(np.zeros(2), [0.0, 1.0]) == pytest.approx(0.5)  # the gap


def test_an_actions_geometry_is_measured_from_the_target_on_the_table() -> None:
    world = World(make_scene("push-high", 1))
    x0 = world.get_state()
    x, y = world.object_positions(x0)[world.target_index, :2]
    distance, along, side = action_geometry(world, x0, np.array([0.0, 0.2, 0.0, 0.0]))
    assert distance == pytest.approx(world.task.goal_distance(world, x0))
    assert along == pytest.approx(0.3 - y) and side == pytest.approx(0.125 - abs(x))
    assert action_geometry(world, x0, np.zeros(4))[1:] == (None, None)


def _records(speed_of, n_episodes: int = 20, seed: int = 1) -> list[dict]:
    """Synthetic records: per episode 8 actions of independent margin and distance (m),
    speed_of(margin, distance) plus noise, which shifts a whole episode and each action."""
    rng = np.random.default_rng(seed)
    records = []
    for e in range(n_episodes):
        d = np.sort(rng.uniform(0.0, 0.4, 8))[::-1]
        m = rng.uniform(0.05, 0.5, 8)
        v = speed_of(m, d) + rng.normal(0, 0.02) + rng.normal(0, 0.01, 8)
        records.append({"scenario": "push-high", "planner": "tampc", "level": "medium",
                        "uncertainty_b": 0.075, "seed": 100000 + e, "success": True,
                        "action_speeds": v.tolist(), "action_goal_distances_m": d.tolist(),
                        "action_edge_margins_m": m.tolist(),
                        "action_side_margins_m": [0.1] * 8, "goal_size_m": 0.04})
    return records


def test_speed_that_follows_the_margin_has_a_positive_slope_whose_interval_excludes_0() -> None:
    table = action_table(_records(lambda m, d: 0.05 + 0.3 * m + 0.2 * d))
    f = fits(table)[("push-high", "medium", "tampc")]
    assert (f.n_actions, f.n_episodes) == (160, 20)
    assert f.coef[1] == pytest.approx(0.3, abs=0.05) and f.ci[1, 0] > 0
    assert f.ci[2, 0] > 0  # and the distance's too
    assert fits(table, "side")[("push-high", "medium", "tampc")] is None  # side: constant


def test_speed_that_follows_the_distance_alone_has_an_interval_on_the_margin_holding_0(
        ) -> None:
    table = action_table(_records(lambda m, d: 0.05 + 0.5 * d))
    f = fit(table.speed, table.margin, table.distance, table.episode)
    assert f.ci[1, 0] < 0 < f.ci[1, 1] and f.ci[2, 0] > 0.4
    again = fit(table.speed, table.margin, table.distance, table.episode)
    assert np.array_equal(f.ci, again.ci)  # the bootstrap's seed is fixed


def _straight(speed_of, planner: str) -> list[dict]:
    """Push-high's and push-low's records of pushes straight at the goal: the margin is
    the distance plus the scenario's far edge beyond the goal (0.19 and 0.35 m)."""
    records = []
    for scenario, beyond, seed in (("push-high", 0.19, 1), ("push-low", 0.35, 2)):
        for r in _records(speed_of, seed=seed):
            m = np.asarray(r["action_goal_distances_m"]) + beyond
            v = np.asarray(r["action_speeds"]) + speed_of(m, 0.0) - speed_of(
                np.asarray(r["action_edge_margins_m"]), 0.0)
            records.append({**r, "scenario": scenario, "planner": planner,
                            "action_edge_margins_m": m.tolist(), "action_speeds": v.tolist()})
    return records


def test_pooled_across_scenarios_the_room_a_task_leaves_tells_margin_from_distance() -> None:
    adapts = action_table(_straight(lambda m, d: 0.05 + 0.3 * m + 0.2 * d, "tampc"))
    blind = action_table(_straight(lambda m, d: 0.05 + 0.5 * d, "uampc"))
    for table in (adapts, blind):  # within a scenario margin and distance are collinear
        assert all(f is None for f in fits(table).values())
    f = fits(adapts, pooled=True)[("push-high+push-low", "medium", "tampc")]
    assert (f.n_actions, f.n_episodes) == (320, 40)
    assert f.coef[1] == pytest.approx(0.3, abs=0.05) and f.ci[1, 0] > 0
    g = fits(blind, pooled=True)[("push-high+push-low", "medium", "uampc")]
    assert g.ci[1, 0] < 0 < g.ci[1, 1] and g.coef[2] == pytest.approx(0.5, abs=0.05)
    text = adaptivity_table(_straight(lambda m, d: 0.05 + 0.3 * m + 0.2 * d, "tampc"))
    assert "| push-high+push-low | medium (0.075) | tampc | 320 | 40 |" in text
    assert "| push-low | medium (0.075) | tampc | 160 | 20 | – |" in text  # no fit alone
    one = action_table(_records(lambda m, d: 0.1 + 0 * m))
    assert fits(one, pooled=True) == {}  # one scenario: nothing to pool


def test_records_without_the_geometry_say_so_in_one_line(tmp_path: Path, capsys) -> None:
    old = _records(lambda m, d: 0.1 + 0 * m, n_episodes=3)
    for r in old:
        for k in ("action_goal_distances_m", "action_edge_margins_m",
                  "action_side_margins_m", "goal_size_m"):
            del r[k]
    assert not len(action_table(old).speed)
    assert adaptivity_table(old).startswith("Adaptivity: not recorded")
    assert len(adaptivity_table(old).splitlines()) == 1
    d = tmp_path / "old"
    d.mkdir()
    text = "".join(json.dumps({**r, "total_time_s": 1.0, "planning_time_s": 0.1,
                               "n_actions": 8, "execution_time_s": 0.9}) + "\n" for r in old)
    (d / "results.jsonl.gz").write_bytes(gzip.compress(text.encode()))
    assert main(["report", str(d), "--plot"]) == 0
    assert "Adaptivity: not recorded" in capsys.readouterr().out
    assert not (d / "adaptivity.png").exists()
    new = tmp_path / "new"
    new.mkdir()
    text = "".join(json.dumps({**r, "total_time_s": 1.0, "planning_time_s": 0.1,
                               "n_actions": 8, "execution_time_s": 0.9}) + "\n"
                   for r in _records(lambda m, d: 0.05 + 0.3 * m))
    (new / "results.jsonl").write_text(text)
    assert main(["report", str(new), "--plot"]) == 0
    out = capsys.readouterr().out
    assert "| push-high | medium (0.075) | tampc | 160 | 20 | 0.29 [0.28, 0.31] |" in out
    assert (new / "adaptivity.png").stat().st_size > 0


def test_a_real_episode_records_the_geometry_of_every_action() -> None:
    scene = make_scene("push-high", 1)
    r = run_episode(scene, "mpc", 0.0, 1, config_of(scene, nthread=1))  # many slow actions
    n = len(r.action_speeds)
    assert n >= 5 and len(r.action_goal_distances_m) == len(r.action_edge_margins_m) == n
    assert len(r.action_side_margins_m) == n and r.goal_size_m == scene.goal.radius
    world = World(scene)
    assert r.action_goal_distances_m[0] == pytest.approx(
        world.task.goal_distance(world, world.get_state()), abs=1e-4)
    assert r.action_goal_distances_m == sorted(r.action_goal_distances_m, reverse=True)
    assert all(0 < m < 0.6 for m in r.action_edge_margins_m)
    assert EpisodeResult.from_dict(json.loads(json.dumps(r.to_dict()))) == r
    old = {k: v for k, v in r.to_dict().items() if not k.startswith("action_") or
           k == "action_speeds"}
    del old["goal_size_m"]
    assert EpisodeResult.from_dict(old).goal_size_m is None  # older records still read
