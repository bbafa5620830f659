"""Tests of the preflight, `bringup --check`: against the protocol fakes (--robot ur5) and the
sim bridge (--robot sim).

A healthy fake cell passes every check (exit 0, every line ok, the JSON record says so);
each thing a fake withholds (preflight_cases.CASES: a missing rigid body, a body not
tracked, a protective stop, the program not running, a gripper not activated, a slow RTDE
or NatNet stream, a bad calibration field) fails its check, naming the reason, while the
other checks still run and report (exit 3). The fakes never receive a motion command, a
gripper SET or a dashboard command that changes anything. Each check measures for 1 s.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
import test_ur5_driver as ur5
from fakes.ur_controller import STOP_SCRIPT
from geometry_msgs.msg import PoseStamped
from preflight_cases import CASES, UR5_CHECKS, Case, Cell, check_cmd, fake_cell, run_check

from rostools import bringup_domain, ros_env
from tamp_planner.ros.interface import SENSOR_QOS, TOOL_POSE

scene, files = ur5.scene, ur5.files  #: the driver tests' fixtures: push-low seed 0, calibration
#: all the fake dashboard may hear (the words ur_rtde's DashboardClient sends for the check's
#: queries, arm_worker.DASHBOARD_QUERIES): never stop, play, unlock, power or brakes
READ_ONLY = {"PolyscopeVersion", "robotmode", "safetymode", "running", "programState"}
SIM_CHECKS = ["scene", "ROS domain", "sim bridge", "stream /ur5/tool_pose",
              "stream /ur5/joint_states", "stream /optitrack/object/pose"]


def assert_nothing_moved(cell: Cell, pose_before) -> None:
    """No motion command reached the fakes: at most the stopScript that ends ur_rtde's
    control script, no RTDE watchdog, no gripper SET, only read-only dashboard queries."""
    ur, grip, _ = cell
    commands = {e.data[0] for e in ur.events_of("command")}
    assert commands <= {STOP_SCRIPT}, commands
    assert not ur.events_of("watchdog_armed")
    asked = {e.data[0] for e in ur.events_of("dashboard")}
    assert asked <= READ_ONLY, asked
    assert grip.sets == [], grip.sets
    assert np.allclose(ur.tool_pose(), pose_before, atol=1e-9) and not ur.tool_velocity().any()
    assert not ur.program_running  # the control script was stopped again (or never ran)


def test_a_healthy_cell_passes_every_check_and_nothing_moves(scene, files) -> None:
    with fake_cell(scene) as cell:
        before = cell[0].tool_pose()
        result = run_check(check_cmd(files, "--domain", bringup_domain(80), "--json"),
                           ros_env(80))
        assert_nothing_moved(cell, before)
        uploaded = len(cell[0].scripts)
    print(result.stdout)
    assert result.code == 0, result.stdout + result.stderr
    assert list(result.lines) == UR5_CHECKS
    assert all(ok for ok, _ in result.lines.values())
    record = result.record
    assert record["ok"] is True and record["failed"] == [] and record["check"] == "ur5"
    assert [c["name"] for c in record["checks"]] == UR5_CHECKS
    assert all(c["ok"] for c in record["checks"])
    values = {c["name"]: c["values"] for c in record["checks"]}
    assert values["RTDE rate"]["rate_hz"] >= 0.9 * values["RTDE rate"]["expected_hz"]
    assert values["motion capture"]["motive_hz"] > 100
    assert math.isclose(values["rigid body 'object'"]["latency_s"], 0.02, abs_tol=0.005)
    assert values["gripper"]["STA"] == 3
    assert values["control program"]["dashboard_running"] is True and uploaded == 1


#: the longest cases (ur_rtde's fixed 5 s wait for its script; the NatNet ones) run in
#: `make test-slow`, to keep the default suite's time; the other five stay in it
SLOW_CASES = ("program not running", "body not tracked", "slow NatNet stream")


@pytest.mark.parametrize("case", [
    pytest.param(c, id=c.name, marks=[pytest.mark.slow] if c.name in SLOW_CASES else [])
    for c in CASES])
def test_each_withheld_thing_fails_its_check_and_the_others_report(scene, files,
                                                                   case: Case) -> None:
    with fake_cell(scene, case.activated) as cell:
        case.withhold(cell, files["calibration"])
        before = cell[0].tool_pose()
        result = run_check(check_cmd(files, "--domain", bringup_domain(81), "--json"),
                           ros_env(81))
        assert_nothing_moved(cell, before)
        activation = cell[1].registers["STA"]
    print(result.stdout)
    assert result.code == 3, result.stdout + result.stderr
    assert list(result.lines) == UR5_CHECKS  # every check ran and reported
    bad = {name for name, (ok, _) in result.lines.items() if not ok}
    assert case.fails in bad and bad <= {case.fails, *case.also}, bad
    line = result.lines[case.fails][1]
    assert case.reason in line and "to do: " in line, line
    assert result.record["ok"] is False and set(result.record["failed"]) == bad
    assert activation == (3 if case.activated else 0)  # never activated by the check


def test_sim_check_streams_at_their_rates_and_no_command_is_sent(tmp_path) -> None:
    """With a parameter file that sets the bridge's pose rate to 60 Hz: the streams are
    measured against the rate the bridge was given."""
    params = tmp_path / "params.yaml"
    params.write_text("tamp_sim_bridge:\n  ros__parameters:\n    pose_rate_hz: 60.0\n")
    result = run_check(ur5.BRINGUP + ["--robot", "sim", "--scenario", "push-low", "--seed", "0",
                                      "--params-file", str(params), "--check",
                                      "--check-seconds", "1", "--domain", bringup_domain(82),
                                      "--json"], ros_env(82))
    print(result.stdout)
    assert result.code == 0, result.stdout + result.stderr
    assert list(result.lines) == SIM_CHECKS[:1] + ["parameter file"] + SIM_CHECKS[1:]
    assert all(ok for ok, _ in result.lines.values())
    values = {c["name"]: c["values"] for c in result.record["checks"]}
    bridge = values["sim bridge"]
    assert bridge["exit"] == 0 and bridge["fastest_m_s"] == 0 and bridge["fastest_rad_s"] == 0
    for name in SIM_CHECKS[3:]:
        stream = values[name]
        assert stream["expected_hz"] == 60.0 and stream["rate_hz"] < 90, stream  # not 120


def test_sim_check_names_another_stack_on_the_domain_and_a_bad_scene(tmp_path,
                                                                     probe_on) -> None:
    probe = probe_on(83)  # another stack's tool pose on the domain the check is given
    pub = probe.node.create_publisher(PoseStamped, TOOL_POSE, SENSOR_QOS)
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: bad\ntable: {}\n")
    result = run_check(ur5.BRINGUP + ["--robot", "sim", "--scene", str(bad), "--check",
                                      "--check-seconds", "1", "--domain", bringup_domain(83),
                                      "--json"], ros_env(83))
    del pub
    print(result.stdout)
    assert result.code == 3, result.stdout + result.stderr
    assert list(result.lines) == SIM_CHECKS[:5]  # no scene: no object stream to name
    scene_ok, scene_line = result.lines["scene"]
    domain_ok, domain_line = result.lines["ROS domain"]
    assert not scene_ok and str(bad) in scene_line, scene_line
    assert not domain_ok and TOOL_POSE in domain_line and "to do: " in domain_line
    assert not result.lines["sim bridge"][0]  # not started on a busy domain
    assert set(result.record["failed"]) == set(SIM_CHECKS[:5])


@pytest.mark.parametrize("args", [["--check-seconds", "0"], ["--robot", "ur5"]])
def test_bad_check_arguments_exit_2_with_one_line(args) -> None:
    done = subprocess.run(ur5.BRINGUP + ["--check", *args], capture_output=True, text=True,
                          timeout=60)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr


def test_the_driver_side_of_the_check_imports_without_ros() -> None:
    """tamp_ur5_driver.preflight (the probes) needs no rclpy: it imports with ROS blocked."""
    block = ("import sys\n"
             "class Block:\n"
             "    def find_spec(self, name, path=None, target=None):\n"
             "        if name.split('.')[0] in ('rclpy', 'rosidl_runtime_py'):\n"
             "            raise ImportError('blocked ROS import: ' + name)\n"
             "sys.meta_path.insert(0, Block())\n"
             "import tamp_ur5_driver.preflight\n")
    done = subprocess.run([sys.executable, "-c", block], capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 0, done.stderr
