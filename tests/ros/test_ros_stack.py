"""The ROS 2 stack end to end: bringup, planner node safety, MCAP of a whole episode.

Each test runs its nodes as processes on a ROS domain of its own (60-69), discovery kept
on localhost; the in-process probe listens and publishes on the same domain.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, TwistStamped
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.duration import Duration
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from rostools import START_TIMEOUT_S, Probe, Starter, bringup_domain, ros_domain, ros_env
from tamp_planner.config import PlannerConfig
from tamp_planner.episode import run_episode
from tamp_planner.ros import interface
from tamp_planner.scenarios import make_scene
from tamp_planner.topics import status_values

ROOT = Path(__file__).resolve().parents[2]
BRINGUP = [sys.executable, str(ROOT / "bringup_scripts" / "bringup.py")]
PLANNER = [sys.executable, "-m", "tamp_planner.ros.planner_node"]
BRIDGE = [sys.executable, "-m", "tamp_sim_bridge.bridge_node"]


def _ros_args(**params: object) -> list[str]:
    out = ["--ros-args"]
    for name, value in params.items():
        out += ["-p", f"{name}:={value}"]
    return out


def _scene_file(tmp_path: Path, task: str = "push-low", seed: int = 3) -> Path:
    path = tmp_path / f"{task}-{seed}.yaml"
    path.write_text(make_scene(task, seed).to_yaml())
    return path


def _status(probe: Probe) -> list[tuple[float, dict[str, str]]]:
    return [(t, status_values(m)) for t, m in probe.messages(interface.STATUS)]


def _wait(predicate, what: str, timeout_s: float = START_TIMEOUT_S) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.02)


def test_full_episode_over_ros_succeeds_and_is_recorded(tmp_path: Path) -> None:
    mcap = tmp_path / "run.mcap"
    done = subprocess.run(BRINGUP + ["--robot", "sim", "--scenario", "push-low", "--seed", "3",
                                     "--record", str(mcap), "--domain", bringup_domain(60),
                                     "--json"],
                          capture_output=True, text=True, timeout=240, env=ros_env(60))
    assert done.returncode == 0, done.stdout + done.stderr
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    assert summary["success"] is True and summary["failure"] is None
    assert summary["n_actions"] >= 1 and len(summary["decision_times_s"]) == summary["n_actions"]
    assert summary["mcap"] == str(mcap.resolve())
    # one loop: the in-process episode of the same scene and seed reports the same fields
    local = run_episode(make_scene("push-low", 3), "tampc", 0.075, 3).to_dict()
    assert set(summary) == set(local) | {"robot", "mcap", "wall_time_s", "recording"}
    for key in ("scenario", "planner", "uncertainty_b", "seed", "scene"):
        assert summary[key] == local[key], key
    for key, value in local.items():
        assert type(summary[key]) is type(value) or value is None, key
    assert summary["total_time_s"] == pytest.approx(
        summary["planning_time_s"] + summary["execution_time_s"])
    assert len(summary["action_speeds"]) == summary["n_actions"]
    # the first decision was begun from the scene and repaired for the first poses, which
    # the exact sim bridge publishes as the scene file gives them (lookahead_first_from_scene)
    assert summary["repairs"][0] == "first"
    assert summary["prediction_errors_m"][0] == pytest.approx(0.0, abs=1e-3)
    assert local["prediction_errors_m"][0] is None  # in-process: from scratch
    topics: dict[str, int] = {}
    with mcap.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        for schema, channel, _msg, decoded in reader.iter_decoded_messages():
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            assert "offered_qos_profiles" in channel.metadata
            topics[channel.topic] = topics.get(channel.topic, 0) + 1
            if channel.topic == interface.STATUS:
                last_status = status_values(decoded)
            if channel.topic == interface.SCENE:
                last_scene = decoded
    for topic in (interface.body_topic("object"), interface.TOOL_POSE, interface.CMD_VEL,
                  interface.STATUS, interface.PLAN, interface.JOINT_STATES):
        assert topics.get(topic, 0) > 0, (topic, topics)
    assert last_status["state"] == "success"
    # the scene on the wire: every object of the scene, by name, in frame table
    assert topics.get(interface.SCENE, 0) > 0, topics
    assert {m.text for m in last_scene.markers if m.ns == "objects"} == {
        o.name for o in make_scene("push-low", 3).objects}
    assert {m.header.frame_id for m in last_scene.markers} == {interface.FRAME}


def test_a_planner_in_the_nodes_own_process_runs_the_episode_over_ros(tmp_path: Path) -> None:
    """planner_process=false: the node's planner runs in its own process, in a thread,
    not in the child process (`tamp_planner.remote`) the node starts by default (the full
    episodes of this suite run that one). With lookahead_at_rest=true it repairs from the
    poses once they rest, before t_rest is over: the first push here is slow (0.17 m/s),
    so its object rests within it."""
    done = subprocess.run(BRINGUP + ["--robot", "sim", "--scenario", "push-low", "--seed", "3",
                                     "--param", "planner_process=false",
                                     "--param", "lookahead_at_rest=true",
                                     "--domain", bringup_domain(62), "--json"],
                          capture_output=True, text=True, timeout=240, env=ros_env(62))
    assert done.returncode == 0, done.stdout + done.stderr
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    assert summary["success"] is True, summary
    assert summary["n_actions"] >= 2 and min(summary["decision_steps"]) > 0
    rests = summary["decision_rest_s"]
    assert len(rests) == summary["n_actions"] and rests[0] is None, rests
    assert rests[1] is not None, rests
    dt, t_rest = PlannerConfig.dt, PlannerConfig.t_rest
    assert all(dt <= t <= dt + t_rest + 0.05 for t in rests[1:] if t is not None), rests


def test_bringup_three_times_faster_than_real_time_is_whole_and_calibrates(
        tmp_path: Path) -> None:
    """At --real-time-factor 3 every node goes by the bridge's /clock: no command is
    stamped on another clock (the bridge ignores none), the commands come at 50 Hz of sim
    time (±20%; on the wall clock they would come at a third of that), each action holds
    at least half of its dt x 50 Hz (the recording check's 80% passes, exit 0, or it
    refuses the run only for actions short of that, exit 4), and `tamp calibrate` reads
    the actions in sim time. MPC, which kept the object in 200 of 200 push-high scenes at
    medium (docs/results.md) and decides in milliseconds: the test is of the clocks, and
    TAMPC dropped the object of this scene in 1 of 5 runs.

    Why exit 4 may pass: the planner streams at 150 Hz of wall time here, and when the VM
    slows (a fresh-clone run planned 1.7x slower than usual), its stream thread misses
    ticks (most likely: a command lost on the way would look the same): 16-19 commands in
    4 of 14 actions. The check counts against dt x rate, not against what was sent, and
    calls it a hole (docs/ros.md, "Reliability")."""
    mcap = tmp_path / "run.mcap"
    done = subprocess.run(BRINGUP + ["--robot", "sim", "--scenario", "push-high", "--seed", "5",
                                     "--planner", "mpc",
                                     "--real-time-factor", "3", "--record", str(mcap),
                                     "--domain", bringup_domain(61), "--json"],
                          capture_output=True, text=True, timeout=240, env=ros_env(61))
    assert done.returncode in (0, 4), done.stdout + done.stderr
    summary = json.loads(done.stdout.strip().splitlines()[-1])
    assert summary["success"] and summary["n_actions"] >= 1, summary
    short = [re.fullmatch(r"/tamp/cmd_vel has (\d+) commands for action \d+ \(needs 20 of 25\)",
                          line) for line in summary["recording"]]
    assert (done.returncode == 4) == bool(short), summary["recording"]
    assert all(m and int(m.group(1)) >= 13 for m in short), summary["recording"]
    print("actions short of 20 commands:", summary["recording"])
    ignored = [line for line in done.stderr.splitlines() if "ignored cmd_vel" in line]
    assert ignored == []
    exit_line = next(line for line in done.stderr.splitlines() if "commands clamped" in line)
    assert " 0 ignored," in exit_line, exit_line
    # the commands are stamped in sim time, which the recording's /clock carries
    clock, stamps = [], []
    with mcap.open("rb") as f:
        for _s, channel, _m, msg in make_reader(f, decoder_factories=[
                DecoderFactory()]).iter_decoded_messages(topics=["/clock", interface.CMD_VEL]):
            t = msg.clock if channel.topic == "/clock" else msg.header.stamp
            (clock if channel.topic == "/clock" else stamps).append(t.sec + 1e-9 * t.nanosec)
    assert clock and stamps and max(stamps) <= max(clock) + 1.0
    assert sum(1 for t in stamps if t > 0) / (max(stamps) - min(t for t in stamps if t > 0)
                                              ) == pytest.approx(50.0, rel=0.2)
    cal = subprocess.run([sys.executable, "-m", "tamp_planner.cli", "calibrate", str(mcap),
                          "--out", str(tmp_path / "cal.json"), "--json"],
                         capture_output=True, text=True, timeout=240)
    assert cal.returncode == 0, cal.stderr
    result = json.loads(cal.stdout.strip().splitlines()[-1])
    assert result["n_actions"] >= 1 and math.isfinite(result["b"]), result


def test_planner_killed_mid_action_the_bridge_stops_the_gripper(tmp_path: Path, procs: Starter,
                                                              probe_on, record_property) -> None:
    scene = _scene_file(tmp_path, "push-low", 3)
    probe = probe_on(62)
    probe.listen(JointState, interface.JOINT_STATES)
    procs(BRIDGE + _ros_args(scene_file=scene, uncertainty="none"), 62, "bridge")
    planner = procs(PLANNER + _ros_args(scene_file=scene, planner="mpc"), 62, "planner")

    def speed(m: JointState) -> float:
        return math.hypot(m.velocity[0], m.velocity[1])

    _wait(lambda: any(speed(m) > 0.01 for _, m in probe.messages(interface.JOINT_STATES)),
          "the planner's first action", timeout_s=60)
    planner.kill()
    t_kill, wall_kill = time.monotonic(), time.time()
    _wait(lambda: any(speed(m) < 1e-3 for _, m in probe.messages(interface.JOINT_STATES, t_kill)),
          "the gripper to stop", timeout_s=5)
    t_stop, stopped = next((t, m) for t, m in probe.messages(interface.JOINT_STATES, t_kill)
                           if speed(m) < 1e-3)
    stamp = stopped.header.stamp.sec + 1e-9 * stopped.header.stamp.nanosec
    print(f"planner SIGKILL -> gripper stopped: heard in {1000 * (t_stop - t_kill):.0f} ms, "
          f"stamped {1000 * (stamp - wall_kill):.0f} ms after the kill")
    record_property("planner_kill_stop_s", round(t_stop - t_kill, 4))
    # The bound is on how far the gripper went on after the kill: at most 0.2 s of the
    # fastest motion heard around it (the watchdog's 0.1 s, then the stop), plus 2 mm. Not
    # on the wall clock: about 1 run in 80 the bridge's physics thread stands still for 3-4 s
    # at the kill, in Fast DDS (its log: "physics fell behind real time ... 3 s of sim time
    # dropped"; docs/ros.md, "Reliability"). The simulated gripper does not move meanwhile,
    # but the stop is heard that much later.
    around = probe.messages(interface.JOINT_STATES, t_kill - 0.1)
    before = [m for t, m in around if t <= t_kill]
    start = before[-1] if before else around[0][1]
    fastest = max(speed(m) for t, m in around if t <= t_stop)
    travelled = math.hypot(stopped.position[0] - start.position[0],
                           stopped.position[1] - start.position[1])
    record_property("planner_kill_travel_m", round(travelled, 4))
    print(f"  travelled {1000 * travelled:.1f} mm after it (fastest {fastest:.3f} m/s)")
    assert travelled <= 0.2 * fastest + 0.002


class FakeMocap:
    """Publishes the scene's start poses as motion capture would, and can go bad."""

    def __init__(self, probe: Probe, scene_path: Path) -> None:
        from tamp_planner.scene import load_scene

        self.scene = load_scene(scene_path)
        self.probe, self.mode, self.sent = probe, "ok", 0
        node = probe.node
        self.obj = node.create_publisher(PoseStamped, interface.body_topic("object"),
                                         interface.SENSOR_QOS)
        self.tool = node.create_publisher(PoseStamped, interface.TOOL_POSE, interface.SENSOR_QOS)
        node.create_timer(0.01, self.tick)

    def tick(self) -> None:
        now = self.probe.node.get_clock().now()
        stamp = now.to_msg()
        x, y, yaw = self.scene.objects[0].pose
        msg = interface.planar_pose_msg(x, y, yaw, 0.04, stamp)
        if self.mode == "nan":
            msg.pose.position.x = float("nan")
        elif self.mode == "inf":
            msg.pose.orientation.z = float("inf")
        elif self.mode == "huge":
            msg.pose.position.y = 1e30
        elif self.mode == "zero_quat":
            msg.pose.orientation.z = msg.pose.orientation.w = 0.0
        elif self.mode == "frame":
            msg.header.frame_id = "world"
        elif self.mode in ("future", "past"):
            shift = Duration(seconds=5.0)
            msg.header.stamp = (now + shift if self.mode == "future" else now - shift).to_msg()
        if self.mode != "silent":
            for _ in range(100 if self.mode == "burst" else 1):  # 10 kHz in bursts
                self.obj.publish(msg)
                self.sent += 1
        gx, gy, gyaw = self.scene.gripper.pose
        self.tool.publish(interface.planar_pose_msg(gx, gy, gyaw, 0.025, stamp))


def _zero_since(probe: Probe, t0: float) -> bool:
    msgs = probe.messages(interface.CMD_VEL, t0)
    return len(msgs) >= 3 and all(m.twist.linear.x == 0.0 and m.twist.linear.y == 0.0
                                  for _, m in msgs[-3:])


BAD_MOCAP = [("nan", "not finite"), ("silent", "stale"), ("inf", "not finite"),
             ("huge", "off the cell"), ("zero_quat", "not a rotation"),
             ("frame", "in frame 'world'"), ("future", "in the future"),
             ("past", "in the past")]


def _thread_load(pid: int) -> dict[int, tuple[int, int]]:
    """Per thread of process pid: (niceness, CPU ticks used so far), from /proc."""
    out = {}
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            fields = (task / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:  # the thread ended meanwhile
            continue
        out[int(task.name)] = (int(fields[16]), int(fields[11]) + int(fields[12]))
    return out


def test_every_thread_of_the_planner_node_that_works_runs_at_one_niceness(
        tmp_path: Path, procs: Starter, probe_on) -> None:
    """One niceness per GIL (priority.py): mid-episode every thread of the planner node
    that uses the CPU runs at the raised niceness (a thread at normal priority holding the
    GIL would hold the command stream back), and the planning child, the one that plans,
    at the test's own (normal) niceness."""
    from test_ur5_driver import children, granted_niceness

    raised, base = granted_niceness(), os.getpriority(os.PRIO_PROCESS, 0)  # equal: no CAP
    scene = _scene_file(tmp_path, "push-high", 1)
    probe = probe_on(63)
    probe.listen(JointState, interface.JOINT_STATES)
    procs(BRIDGE + _ros_args(scene_file=scene), 63, "bridge")
    planner = procs(PLANNER + _ros_args(scene_file=scene), 63, "planner")
    _wait(lambda: any(math.hypot(*m.velocity[:2]) > 0.01
                      for _, m in probe.messages(interface.JOINT_STATES)),
          "the planner's first action", timeout_s=60)
    before = _thread_load(planner.pid)
    time.sleep(2.0)  # pushes, rests and repairs
    after = _thread_load(planner.pid)
    # the main thread is left out: run_node keeps it at normal priority, waiting for the
    # stop, and a wake-up of it now and then is charged a whole clock tick (1 run in 17)
    busy = {tid: nice for tid, (nice, ticks) in after.items()
            if tid in before and ticks > before[tid][1] and tid != planner.pid}
    assert busy and set(busy.values()) == {raised}, (busy, raised)
    planning = [int(kid) for kid in children(planner.pid)
                if b"spawn_main" in Path(f"/proc/{kid}/cmdline").read_bytes()]
    assert len(planning) == 1, planning
    assert {nice for nice, _ in _thread_load(planning[0]).values()} == {base}


@pytest.mark.parametrize(("mode", "reason"), BAD_MOCAP)
def test_bad_motion_capture_gives_zero_command_and_a_reason(tmp_path: Path, procs: Starter,
                                                            probe_on, mode: str,
                                                            reason: str) -> None:
    domain = 63
    scene = _scene_file(tmp_path, "push-low", 3)
    probe = probe_on(domain)
    probe.listen(TwistStamped, interface.CMD_VEL, interface.COMMAND_QOS)
    probe.listen(DiagnosticArray, interface.STATUS, interface.RELIABLE_QOS)
    mocap = FakeMocap(probe, scene)
    procs(PLANNER + _ros_args(scene_file=scene, planner="mpc"), domain, "planner")
    # the fake world never moves, so the planner keeps commanding its first push
    _wait(lambda: any(abs(m.twist.linear.y) > 0 for _, m in probe.messages(interface.CMD_VEL)),
          "a non-zero command", timeout_s=60)
    mocap.mode = mode
    t_bad = time.monotonic()
    _wait(lambda: _zero_since(probe, t_bad + 0.25), "a zero command stream", timeout_s=5)
    _wait(lambda: any(reason in s.get("reason", "") for t, s in _status(probe) if t > t_bad),
          f"a status saying {reason!r}", timeout_s=5)
    first_zero = next(t for t, m in probe.messages(interface.CMD_VEL, t_bad)
                      if m.twist.linear.x == 0.0 and m.twist.linear.y == 0.0)
    print(f"{mode} motion capture -> zero command after {1000 * (first_zero - t_bad):.0f} ms")
    assert first_zero - t_bad < 0.4
    if mode != "silent":  # the refused poses are counted in the status
        assert int(_status(probe)[-1][1]["refused_poses"]) > 0


def test_a_10_khz_burst_of_poses_leaves_the_planner_commanding(tmp_path: Path, procs: Starter,
                                                               probe_on) -> None:
    """Under a 10 kHz burst of poses the planner still streams 50 commands/s. They are
    counted by their stamps (the planner's clock) from a subscription deep enough to hold
    them: the probe itself publishes the burst, and a depth-1 subscription of its busy
    executor loses commands the planner did send (seen: 28/s counted, 50/s sent)."""
    scene = _scene_file(tmp_path, "push-low", 3)
    probe = probe_on(65)
    probe.listen(TwistStamped, interface.CMD_VEL, QoSProfile(
        depth=1000, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST))
    mocap = FakeMocap(probe, scene)
    mocap.mode = "burst"
    planner = procs(PLANNER + _ros_args(scene_file=scene, planner="mpc"), 65, "planner")
    _wait(lambda: any(abs(m.twist.linear.y) > 0 for _, m in probe.messages(interface.CMD_VEL)),
          "a non-zero command under the burst", timeout_s=60)
    t0, sent0 = time.monotonic(), mocap.sent
    time.sleep(2.5)
    sent = mocap.sent - sent0
    time.sleep(0.5)  # the last of the window's commands arrive
    stamps = [m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
              for _, m in probe.messages(interface.CMD_VEL, t0)]
    window = [t for t in stamps if stamps[0] <= t < stamps[0] + 2.0]
    print(f"{len(window) / 2.0:.0f} commands/s under {sent / 2.5:.0f} poses/s")
    assert planner.poll() is None and 45 * 2.0 <= len(window) <= 55 * 2.0


@pytest.mark.parametrize(("params", "needle"), [
    ({"warp_drive": "true"}, "warp_drive"),
    ({"planner": "rrt"}, "planner"),
    ({"n_max": 0}, "n_max"),
    ({"dt": "fast"}, "dt"),
    ({"scene_file": "/nonexistent.yaml"}, "scene_file"),
])
def test_planner_node_rejects_bad_parameters(tmp_path: Path, params: dict, needle: str) -> None:
    args = {"scene_file": _scene_file(tmp_path), **params}
    done = subprocess.run(PLANNER + _ros_args(**args), capture_output=True, text=True,
                          timeout=60, env=ros_env(65))
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], done.stderr


def test_bringup_rejects_a_bad_scene_file(tmp_path: Path) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text("task: push\n")
    done = subprocess.run(BRINGUP + ["--scene", str(bad), "--record", str(tmp_path / "x.mcap")],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and "table" in done.stderr


def test_bringup_stops_cleanly_on_sigint(tmp_path: Path) -> None:
    mcap = tmp_path / "int.mcap"
    proc = subprocess.Popen(BRINGUP + ["--scenario", "push-high", "--seed", "2", "--planner", "mpc",
                                       "--record", str(mcap), "--domain", bringup_domain(66)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env=ros_env(66))
    try:
        probe = Probe(66)
        probe.listen(DiagnosticArray, interface.STATUS, interface.RELIABLE_QOS)
        _wait(lambda: any(s.get("state") == "running" for _, s in _status(probe)), "running")
        probe.close()
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 3 and "interrupted" in out
    with mcap.open("rb") as f:  # closed cleanly: the summary is there
        assert make_reader(f).get_summary() is not None


@pytest.mark.slow
def test_a_planner_node_decides_against_a_replayed_recording(tmp_path: Path, procs: Starter,
                                                             probe_on) -> None:
    """Debugging against a log: replay a recorded run's poses into a fresh planner node."""
    mcap = tmp_path / "run.mcap"
    done = subprocess.run(BRINGUP + ["--scenario", "push-low", "--seed", "3", "--record", str(mcap),
                                     "--domain", bringup_domain(67), "--json"],
                          capture_output=True, text=True, timeout=240, env=ros_env(67))
    assert done.returncode == 0, done.stdout + done.stderr
    recorded = json.loads(done.stdout.strip().splitlines()[-1])
    probe = probe_on(68)
    probe.listen(TwistStamped, interface.CMD_VEL, interface.COMMAND_QOS)
    scene = tmp_path / "scene.yaml"
    scene.write_text(make_scene("push-low", 3).to_yaml())
    # on the recording's clock: the poses carry their recorded stamps, which a planner on
    # wall time refuses as stamped in the past
    procs(PLANNER + _ros_args(scene_file=scene, seed=3, use_sim_time="true"), 68, "planner")
    probe.wait_matched(interface.CMD_VEL)  # or the first commands may go unheard
    topics = [interface.body_topic("object"), interface.TOOL_POSE, interface.JOINT_STATES]
    replay = subprocess.run([sys.executable, str(ROOT / "bringup_scripts" / "replay.py"),
                             str(mcap), "--domain", str(ros_domain(68)), "--topics", *topics,
                             "--wait-subscribers", "1", "--clock"],
                            capture_output=True, text=True, timeout=120, env=ros_env(68))
    assert replay.returncode == 0, replay.stderr
    moving = [m for _, m in probe.messages(interface.CMD_VEL) if abs(m.twist.linear.y) > 0.01]
    assert moving, "the planner never commanded a push from the replayed poses"
    assert recorded["n_actions"] >= 1


def test_clutter_grasp_over_ros_closes_the_fingers_on_the_target(tmp_path: Path) -> None:
    scene = make_scene("clutter", 0)
    lone = dataclasses.replace(scene, objects=(dataclasses.replace(scene.target,
                                                                   pose=(0.0, 0.0, 0.0)),))
    path = tmp_path / "lone.yaml"
    path.write_text(lone.to_yaml())
    mcap = tmp_path / "grasp.mcap"
    done = subprocess.run(BRINGUP + ["--robot", "sim", "--scene", str(path),
                                     "--scenario", "clutter",
                                     "--record", str(mcap), "--domain", bringup_domain(69),
                                     "--json"],
                          capture_output=True, text=True, timeout=240, env=ros_env(69))
    assert done.returncode == 0, done.stdout + done.stderr
    assert json.loads(done.stdout.strip().splitlines()[-1])["success"] is True
    fingers, heard, commanded = [], [], []  # fingers move only on /tamp/gripper_cmd
    with mcap.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _s, channel, message, decoded in reader.iter_decoded_messages(
                topics=[interface.JOINT_STATES, interface.CMD_VEL]):
            if channel.topic == interface.CMD_VEL:
                commanded.append(message.log_time)
            else:
                heard.append(message.log_time)
                fingers.append(decoded.position[list(decoded.name).index("fingers")])
    # bringup starts the planner only once the recorder hears the bridge: the MCAP holds
    # the cell before the first command, fingers fully open
    assert heard and commanded and heard[0] < commanded[0]
    assert fingers[0] == pytest.approx(lone.gripper.opening, abs=1e-3)
    # the fingers closed, and stopped on the target rather than closing on nothing
    assert 0.5 * lone.target.size[0] < fingers[-1] < lone.gripper.opening - 0.005


@pytest.mark.parametrize("task", ["push", "clutter"])
def test_the_planner_nodes_parameter_defaults_are_the_tasks_config(task: str) -> None:
    from tamp_planner.config import flat_settings
    from tamp_planner.ros.params import ParamError, parse_params, planner_config
    from tamp_planner.ros.planner_node import PlannerNodeParams
    from tamp_planner.task import config_of, task_of

    expected = config_of(task)
    values = {k: 0 if v is None else v for k, v in flat_settings(expected).items()}
    p = parse_params(PlannerNodeParams, {"scene_file": "s.yaml", **values})
    assert planner_config(task_of(task).config, p.settings) == expected  # None survives as 0
    assert (values["physics.noise_reach"] == 0.0) == (expected.physics.noise_reach is None)
    bad = parse_params(PlannerNodeParams, {"scene_file": "s.yaml", "physics.noise_reach": -1.0})
    with pytest.raises(ParamError, match="physics.noise_reach") as err:
        planner_config(task_of(task).config, bad.settings)
    assert err.value.name == "physics.noise_reach"


def test_the_planner_node_plans_in_a_process_of_its_own_unless_told_otherwise(
        tmp_path: Path) -> None:
    """NODE_SETTINGS: the node's own default over the task's, which a given setting
    overrides; in-process the task's default (off) stays, and the example file says it."""
    from tamp_planner.ros.params_example import NODES, example_yaml
    from tamp_planner.ros.planner_params import NODE_SETTINGS, parse_params
    from tamp_planner.task import config_of

    scene = tmp_path / "scene.yaml"
    scene.write_text(make_scene("push-high", 1).to_yaml())
    assert NODE_SETTINGS == {"planner_process": True}
    assert config_of("push").planner_process is False
    assert parse_params({"scene_file": str(scene)}).config.planner_process is True
    given = parse_params({"scene_file": str(scene), "planner_process": False})
    assert given.config.planner_process is False
    assert given.config == config_of("push")
    planner = next(s for s in NODES if s.module.endswith("planner_params"))
    assert "\n    # planner_process: true\n" in example_yaml(planner)


def test_nodes_publish_asynchronously_unless_told_otherwise() -> None:
    from tamp_bringup.processes import node_env
    from tamp_planner.ros.runner import PUBLICATION_MODE, use_stack_middleware

    name, mode = PUBLICATION_MODE
    env: dict[str, str] = {}
    use_stack_middleware(env)
    assert env == {name: mode} == {name: "ASYNCHRONOUS"}
    own = {name: "SYNCHRONOUS"}
    use_stack_middleware(own)
    assert own == {name: "SYNCHRONOUS"}  # a user's choice stands
    assert node_env(7)[name] == os.environ.get(name, "ASYNCHRONOUS")  # bringup's children


NODES = {"tamp-planner-node": "tamp_planner.ros.planner_node",
         "tamp-sim-bridge": "tamp_sim_bridge.bridge_node",
         "tamp-ur5-driver": "tamp_ur5_driver.driver_node"}


@pytest.mark.parametrize("node", NODES)
@pytest.mark.parametrize(("args", "needle"), [(["-p"], "bad ROS arguments"),
                                              (["-p", "warp_drive:=1"], "warp_drive")])
def test_every_node_refuses_bad_arguments_in_one_line(node: str, args: list[str],
                                                      needle: str) -> None:
    done = subprocess.run([sys.executable, "-m", NODES[node], "--ros-args", *args],
                          capture_output=True, text=True, timeout=60, env=ros_env(67))
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert lines[0].startswith(f"{node}: error:") and needle in lines[0], lines
