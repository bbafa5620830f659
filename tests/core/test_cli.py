"""`tamp` command line: output formats and exit codes."""

from __future__ import annotations

import json
import subprocess
import sys

import yaml

from tamp_planner.cli import main

FIELDS = {"scenario", "planner", "uncertainty_b", "seed", "success", "failure", "n_actions",
          "action_speeds", "total_time_s", "planning_time_s", "execution_time_s"}


def _tamp(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "tamp_planner.cli", *args],
                          capture_output=True, text=True, timeout=300)


def test_episode_json_is_one_line_with_the_fields_and_exit_0_on_success() -> None:
    out = _tamp("episode", "--scenario", "push-low", "--planner", "tampc", "--uncertainty",
                "medium", "--seed", "1", "--json")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.strip().splitlines()
    assert len(lines) == 1
    record = json.loads(lines[0])
    assert FIELDS <= set(record)
    assert record["uncertainty_b"] == 0.075 and record["success"] is True
    assert record["failure"] is None and len(record["action_speeds"]) == record["n_actions"]


def test_episode_exit_1_on_failure(capsys) -> None:
    # slow MPC cannot finish within a 3 s limit
    code = main(["episode", "--scenario", "push-low", "--planner", "mpc", "--seed", "2",
                 "--time-limit", "3"])
    text = capsys.readouterr().out
    assert code == 1
    assert "FAILED (timeout)" in text


def test_bad_flags_exit_2_with_one_line() -> None:
    for args in (["episode", "--scenario", "push-low", "--uncertainty", "lots"],
                 ["episode", "--scenario", "push-sideways"],
                 ["episode", "--scenario", "push-low", "--planner", "rrt"]):
        out = _tamp(*args)
        assert out.returncode == 2, args
        assert len(out.stderr.strip().splitlines()) == 1 and "error" in out.stderr


def test_bad_scene_file_exits_2_naming_the_field(tmp_path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump({"task": "push", "table": {"rects": []}, "goal": {},
                                    "objects": [], "gripper": {}}))
    out = _tamp("episode", "--scenario", "push-low", "--scene", str(path))
    assert out.returncode == 2
    assert "table.rects" in out.stderr and len(out.stderr.strip().splitlines()) == 1
    missing = _tamp("episode", "--scenario", "push-low", "--scene", str(tmp_path / "nope.yaml"))
    assert missing.returncode == 2 and "nope.yaml" in missing.stderr


def test_scene_command_prints_loadable_yaml() -> None:
    out = _tamp("scene", "--scenario", "push-high", "--seed", "3")
    assert out.returncode == 0
    d = yaml.safe_load(out.stdout)
    assert d["task"] == "push" and d["meta"]["seed"] == 3


def test_the_old_flags_still_name_the_scenario() -> None:
    """--task and --tasks, the flags' names before the generators were scenarios."""
    assert _tamp("scene", "--task", "push-high", "--seed", "3").stdout == _tamp(
        "scene", "--scenario", "push-high", "--seed", "3").stdout != ""
    from tamp_planner.cli import _parser

    assert _parser().parse_args(["sweep", "--tasks", "push-L", "--out", "x"]).scenarios == [
        "push-L"]
