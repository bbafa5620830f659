"""`tamp bench`: the figures exist, are consistent, and the JSON has the documented keys."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from tamp_planner import bench
from tamp_planner.cli import main
from tamp_planner.scenarios import make_scene
from tamp_planner.task import config_of
from tamp_planner.world import World

KEYS = {"decision_median_s", "decision_p95_s", "steps", "steps_per_s",
        "bare_rollout_steps_per_s", "serial_steps_per_s", "efficiency", "speedup_vs_serial",
        "thread_scaling", "peak_rss_mb"}


def test_bench_json_has_every_figure(capsys) -> None:
    assert main(["bench", "--repeats", "3", "--tries", "2", "--workloads", "tampc/push-low/first",
                 "--json"]) == 0
    result = json.loads(capsys.readouterr().out.strip())
    figures = result["workloads"]["tampc/push-low/first"]
    assert KEYS <= set(figures)
    assert figures["steps"] > 0 and figures["decision_median_s"] > 0
    # the bare replay of the same calls cannot be much slower than the decision itself
    assert 0.0 < figures["efficiency"] < 1.5
    # each ratio is one of the repeats' paired ratios (their median), not a ratio of
    # figures taken apart
    paired = {k: np.array(v) for k, v in figures["paired"].items()}
    assert all(len(v) == 3 for v in paired.values())
    for name, (num, den) in {"efficiency": ("bare_s", "decision_s"),
                             "thread_scaling": ("one_thread_s", "decision_s")}.items():
        ratios = paired[num] / paired[den]
        assert np.isclose(ratios, figures[name]).any(), (name, ratios, figures[name])
    # each paired time is the least of its 2 tries; the decision median is over all 6
    assert figures["tries"] == 2
    assert figures["decision_median_s"] >= np.median(paired["decision_s"])
    # same seed, same work: every repeat of a seeded workload simulates a plausible count
    assert figures["steps"] in paired["steps"]


def test_a_repeat_is_the_same_work_on_one_thread_and_on_every_core() -> None:
    """The 1-thread decision of a seed decides the same from the same rollouts, so
    thread_scaling compares equal work (on every core, short rows are padded to share a
    batch: a few more steps)."""
    w = bench.Workload("tampc", "push-low")
    cfg = config_of("push", nthread=2)
    world = World(make_scene(w.scenario, w.seed), cfg.physics)
    full, one = bench._Decider(w, world, cfg), bench._Decider(w, world, cfg.replace(nthread=1))
    (d_full, steps_full, calls_full), (d_one, steps_one, _) = full.decide(4), one.decide(4)
    np.testing.assert_array_equal(d_full.action, d_one.action)
    np.testing.assert_array_equal(d_full.values, d_one.values)
    assert steps_one <= steps_full <= 1.05 * steps_one
    assert sum(c[1].shape[0] * c[1].shape[1] for c in calls_full) == steps_full
    # the replay runs exactly these calls
    replay = bench.BareReplay(world, 2)
    assert replay.replay(calls_full) > 0.0
    replay.close()
    full.pool.close()
    one.pool.close()


@pytest.mark.parametrize("name", ["rrt/push-low/first", "tampc/push-X/first",
                                  "tampc/push-low/cold", "episode/tampc", "tampc/push-low"])
def test_unknown_workload_is_rejected(capsys, name) -> None:
    assert main(["bench", "--workloads", f"tampc/push-low/first,{name}"]) == 2
    err = capsys.readouterr().err
    assert f"unknown workload {name!r}" in err and "PLANNER/SCENARIO/first|warm" in err


def test_any_planner_on_any_task_is_a_workload(capsys) -> None:
    """A sweep benches its own task's rates (`results/fig8-scale/run.sh` for push-L), so
    the names are a pattern, not only the default set: here MPC on push-low, which the
    default set lacks, decides on its scene of seed 1 as the sweep's MPC would, first and
    warm (again, from its own outcome: MPC samples none)."""
    assert "mpc/push-low/first" not in bench.workload_names()
    assert bench.workload("mpc/push-low/first") == bench.Workload("mpc", "push-low")
    assert bench.workload("uampc/push-L/warm") == bench.Workload("uampc", "push-L", warm=True)
    assert bench.workload("episode/mpc/clutter") == bench.EpisodeWorkload("mpc", "clutter")
    names = ["mpc/push-low/first", "mpc/push-low/warm"]
    assert main(["bench", "--repeats", "1", "--tries", "1", "--workloads", ",".join(names),
                 "--json"]) == 0
    result = json.loads(capsys.readouterr().out.strip())
    assert list(result["workloads"]) == names and result["episodes"] == {}
    for name in names:
        figures = result["workloads"][name]
        assert figures["steps"] > 0 and figures["steps_per_s"] > 0


@pytest.mark.parametrize("flag", ["--repeats", "--tries"])
def test_a_count_below_one_is_rejected(capsys, flag) -> None:
    assert main(["bench", flag, "0"]) == 2
    assert f"{flag} must be >= 1" in capsys.readouterr().err


def test_workload_names_follow_the_documented_pattern() -> None:
    names = [w.name for w in bench.WORKLOADS]
    assert "tampc/push-low/first" in names and "tampc/push-low/warm" in names
    assert any(n.startswith("mpc/") for n in names) and any(n.startswith("uampc/") for n in names)


def test_the_episode_workload_says_how_long_the_robot_waits(capsys) -> None:
    assert main(["bench", "--workloads", "episode/tampc/push-high", "--json"]) == 0
    result = json.loads(capsys.readouterr().out.strip())
    assert result["workloads"] == {}
    modes = result["episodes"]["episode/tampc/push-high"]
    assert set(modes) == {"at-rest", "at-end", "scratch"}
    scratch = modes["scratch"]
    for r in modes.values():
        assert 0.0 < r["waiting_fraction"] < 1.0
        assert r["steps_per_decision"] > 0 and sum(r["repairs"].values()) == r["n_actions"]
    # from scratch the robot waits for all the planning work; ahead, for part of it
    assert scratch["planning_time_s"] == pytest.approx(scratch["planning_compute_s"])
    for ahead in (modes["at-rest"], modes["at-end"]):
        assert ahead["planning_time_s"] < ahead["planning_compute_s"]
        assert set(ahead["repairs"]) - {"first"} <= {"kept", "re-evaluated", "re-planned"}
    assert set(scratch["repairs"]) <= {"first", "scratch"}
    table = bench.table(result)
    assert "| episode/tampc/push-high | at-rest |" in table
    assert re.search(r"\| episode/tampc/push-high \| scratch \|.*\| scratch 100% \|", table)
