"""Behaviour tests of the sim bridge node (tamp_sim_bridge) and its ROS-free parts.

Each ROS test runs the bridge as a subprocess on its own ROS_DOMAIN_ID (80-85) with
localhost-only discovery and watches it from an in-process probe node; the `procs` fixture
kills every subprocess, whatever happens. Timing checks measure rather than assume: the
machine is small and shared.
"""

from __future__ import annotations

import math
import re
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped, TwistStamped
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from fuzz_msgs import burst
from rostools import START_TIMEOUT_S, Probe, Starter, ros_domain, ros_env, wait_matched
from tamp_planner.config import PlannerConfig
from tamp_planner.ros.interface import (
    CLOCK,
    CMD_VEL,
    COMMAND_QOS,
    FRAME,
    GRIPPER_CMD,
    JOINT_STATES,
    TOOL_POSE,
    body_topic,
    twist_msg,
)
from tamp_planner.scenarios import make_scene
from tamp_planner.scene import Scene
from tamp_sim_bridge.params import ParamError, parse_params
from tamp_sim_bridge.sim import DelayLine, Limits, Pacer, Ticker, clamp_twist, workspace_limit

COMMANDER = Path(__file__).resolve().parent / "helpers" / "bridge_commander.py"
BRIDGE = [sys.executable, "-m", "tamp_sim_bridge.bridge_node"]
MAX_LINEAR = PlannerConfig.max_linear_speed  #: the bridge's default limits (m/s)
MAX_FINGER = PlannerConfig.max_finger_speed



@pytest.fixture
def scene() -> Scene:
    """The push-low scene of seed 0 (one object named `object`)."""
    return make_scene("push-low", 0)


@pytest.fixture
def scene_file(tmp_path: Path, scene: Scene) -> Path:
    """The scene written as a YAML file."""
    path = tmp_path / "scene.yaml"
    path.write_text(scene.to_yaml())
    return path


def bridge_cmd(scene_file: Path, /, **params: object) -> list[str]:
    """Command line of the bridge: `-p name:=value` for scene_file and each param (a
    scene_file among params replaces the first)."""
    args = ["--ros-args"]
    for name, value in {"scene_file": scene_file, **params}.items():
        args += ["-p", f"{name}:={value}"]
    return BRIDGE + args


def rates_hz(probe: Probe, topics: list[str], window_s: float) -> list[float]:
    """Messages per second heard on each topic over one measured window of about window_s."""
    t0 = time.monotonic()
    time.sleep(window_s)
    t1 = time.monotonic()
    counts = [sum(1 for t, _ in probe.messages(topic, since=t0) if t <= t1) for topic in topics]
    return [n / (t1 - t0) for n in counts]


# --- ROS-free parts ------------------------------------------------------------------------


def test_clamp_keeps_direction_and_workspace_zeroes_offending_axis() -> None:
    limits = Limits(linear=1.0, yaw=1.5, finger=0.1)
    (vx, vy, wz), clamped = clamp_twist(3.0, 4.0, -9.0, limits)
    assert clamped and math.isclose(math.hypot(vx, vy), 1.0) and math.isclose(vy / vx, 4 / 3)
    assert wz == -1.5
    assert clamp_twist(0.3, 0.0, 0.0, limits) == ((0.3, 0.0, 0.0), False)
    box = (-0.6, 0.6, -0.4, 0.4)
    out, limited = workspace_limit(np.array([1.0, 1.0, 0.2, 0.0]), np.array([0.0, 0.399]),
                                   box, 0.005)
    assert limited and out.tolist() == [1.0, 0.0, 0.2, 0.0]
    out, limited = workspace_limit(np.array([0.0, -1.0, 0.0, 0.0]), np.array([0.0, 0.45]),
                                   box, 0.005)
    assert not limited and out[1] == -1.0  # outside, moving back in: allowed


def test_pacer_has_no_drift_and_drops_time_when_far_behind() -> None:
    now = [0.0]
    pacer = Pacer(4.0, 0.005, clock=lambda: now[0])
    pacer.start(0.0)
    sim_t = 0.0
    for _ in range(60_000):  # 10 wall minutes in uneven 10 ms slices
        now[0] += 0.01 + 0.003 * math.sin(now[0])
        sim_t += pacer.steps_due(sim_t) * 0.005
    assert abs(sim_t - 4.0 * now[0]) <= 0.005
    now[0] += 1.0  # stalled a whole second: give the time up, one step due
    assert pacer.steps_due(sim_t) == 1 and pacer.dropped_s > 3.9


def test_pacer_dates_a_late_step_to_when_it_was_due() -> None:
    now = [10.0]
    pacer = Pacer(2.0, 0.005, clock=lambda: now[0])
    pacer.start(0.0)
    now[0] += 0.05  # 0.1 s of sim time due; a burst of 20 steps catches up
    assert pacer.steps_due(0.0) == 20
    ago = [pacer.due_ago_s(0.005 * (k + 1)) for k in range(20)]
    assert ago[0] == pytest.approx(0.0475) and ago[-1] == pytest.approx(0.0)
    assert all(a > b for a, b in zip(ago[:-1], ago[1:], strict=True))  # each step dated
    assert pacer.due_ago_s(1.0) == 0.0  # a step not yet due is not dated in the future


def test_ticker_and_delay_line() -> None:
    ticker, fired = Ticker(1 / 120), 0
    for k in range(2000):  # 10 s of 5 ms steps
        fired += ticker.due((k + 1) * 0.005)
    assert abs(fired - 1200) <= 1
    line = DelayLine(0.05)
    line.push(0.0, "a")
    assert line.pop_ready(0.045) == [] and line.pop_ready(0.05) == ["a"]


def test_parse_params_rejects_unknown_and_bad_values(scene_file: Path) -> None:
    p = parse_params({"scene_file": str(scene_file), "real_time_factor": 4, "use_sim_time": False})
    assert p.real_time_factor == 4.0 and p.sim_time and p.uncertainty == 0.075
    assert p.reality.exact and p.physics_config.timestep == 0.005
    lab = parse_params({"scene_file": str(scene_file), "reality": "lab",
                        "physics.timestep": 0.01})
    assert lab.reality.name == "lab" and lab.physics_config.timestep == 0.01
    for raw, name in [({"scene_file": str(scene_file), "warp_drive": True}, "warp_drive"),
                      ({}, "scene_file"),
                      ({"scene_file": str(scene_file), "watchdog_s": -1.0}, "watchdog_s"),
                      ({"scene_file": str(scene_file), "seed": True}, "seed"),
                      ({"scene_file": str(scene_file), "reality": "moon"}, "reality"),
                      ({"scene_file": str(scene_file), "physics.warp": 1.0}, "physics.warp"),
                      ({"scene_file": str(scene_file), "physics.timestep": -1.0},
                       "physics.timestep")]:
        with pytest.raises(ParamError) as err:
            parse_params(raw)
        assert err.value.name == name


# --- the node --------------------------------------------------------------------------------


def test_poses_at_rate_in_table_frame_at_start_poses(procs: Starter, probe_on, scene: Scene,
                                                     scene_file: Path) -> None:
    probe = probe_on(80)
    obj_topic = body_topic("object")
    probe.listen(PoseStamped, obj_topic)
    probe.listen(PoseStamped, TOOL_POSE)
    procs(bridge_cmd(scene_file, uncertainty="none"), 80, "bridge")
    probe.wait_for(obj_topic)
    probe.wait_for(TOOL_POSE)
    obj_rate, tool_rate = rates_hz(probe, [obj_topic, TOOL_POSE], 2.0)
    print(f"pose rate: object {obj_rate:.1f} Hz, tool {tool_rate:.1f} Hz")
    assert 80.0 <= obj_rate <= 140.0 and 80.0 <= tool_rate <= 140.0
    _, obj = probe.messages(obj_topic)[-1]
    _, tool = probe.messages(TOOL_POSE)[-1]
    assert obj.header.frame_id == FRAME and tool.header.frame_id == FRAME
    start = scene.objects[0]
    p = obj.pose.position
    assert np.allclose([p.x, p.y, p.z], [*start.pose[:2], start.half_height], atol=1e-3)
    g = tool.pose.position
    assert np.allclose([g.x, g.y], scene.gripper.pose[:2], atol=1e-3)
    assert abs(obj.header.stamp.sec - time.time()) < 5.0  # wall-time stamps in real time


def exit_counts(log: str) -> dict[str, int]:
    """The command counts of the bridge's exit line: clamped, ignored."""
    line = next(x for x in log.splitlines() if "commands clamped" in x)
    words = line.replace(",", "").split()
    return {"clamped": int(words[words.index("commands") - 1]),
            "ignored": int(words[words.index("ignored") - 1])}


def test_commands_move_the_gripper_clamped(procs: Starter, probe_on, scene_file: Path) -> None:
    probe = probe_on(81)
    probe.listen(JointState, JOINT_STATES)
    bridge = procs(bridge_cmd(scene_file, uncertainty="none"), 81, "bridge")
    pub = probe.node.create_publisher(TwistStamped, CMD_VEL, COMMAND_QOS)
    fingers = probe.node.create_publisher(Float64, GRIPPER_CMD, COMMAND_QOS)
    wait_matched(pub)
    wait_matched(fingers)
    probe.wait_for(JOINT_STATES)
    start = probe.messages(JOINT_STATES)[-1][1].position
    stamp = probe.node.get_clock().now().to_msg
    pub.publish(twist_msg(math.nan, 0.0, 0.0, stamp()))  # ignored, taken as zero
    time.sleep(0.1)
    t0 = time.monotonic()
    for k in range(25):  # 3 m/s along +y and closing at 1 m/s, at 50 Hz for 0.5 s
        pub.publish(twist_msg(0.0, 3.0, 0.0, stamp()))
        fingers.publish(Float64(data=-1.0))
        time.sleep(max(0.0, t0 + (k + 1) * 0.02 - time.monotonic()))
    time.sleep(0.3)
    states = [m for _, m in probe.messages(JOINT_STATES, since=t0)]
    vy = max(m.velocity[1] for m in states)
    v_finger = min(m.velocity[3] for m in states)
    end = states[-1].position
    print(f"max observed y velocity {vy:.4f} m/s, moved {end[1] - start[1]:.3f} m; "
          f"fastest finger {v_finger:.4f} m/s")
    assert 0.9 * MAX_LINEAR < vy <= MAX_LINEAR + 0.02 and end[1] - start[1] > 0.2
    # The finger joint overshoots its command by up to ~16% as it starts (the other finger
    # follows through a soft equality); unclamped, it would close at 1 m/s.
    assert -1.25 * MAX_FINGER <= v_finger < -0.9 * MAX_FINGER and end[3] < start[3] - 0.02
    bridge.send_signal(signal.SIGINT)
    assert bridge.wait(timeout=10) == 0
    counts = exit_counts(bridge.log_path.read_text())
    assert counts["clamped"] >= 40 and counts["ignored"] == 1, counts


def test_watchdog_stops_the_gripper_when_commands_stop(procs: Starter, probe_on, scene: Scene,
                                                       tmp_path: Path, record_property) -> None:
    # Along +y with the object moved out of the way. (Stopping along x, the gripper's x
    # velocity rings at 5-8 mm/s for 40-80 ms more as the fingers swing on their slides;
    # that is the world model, not the watchdog.)
    clear = replace(scene, objects=(replace(scene.objects[0], pose=(0.3, -0.2, 0.0)),))
    clear_file = tmp_path / "clear.yaml"
    clear_file.write_text(clear.to_yaml())
    probe = probe_on(82)
    probe.listen(JointState, JOINT_STATES)
    procs(bridge_cmd(clear_file, uncertainty="none"), 82, "bridge")
    probe.wait_for(JOINT_STATES)
    commander = procs([sys.executable, str(COMMANDER), "--domain", str(ros_domain(82)),
                       "--vy", "0.3"], 82, "commander")

    def speed(m: JointState) -> float:
        return math.hypot(m.velocity[0], m.velocity[1])

    deadline = time.monotonic() + START_TIMEOUT_S
    while not any(speed(m) > 0.29 for _, m in probe.messages(JOINT_STATES)):
        assert time.monotonic() < deadline, "the commander never moved the gripper"
        time.sleep(0.02)
    time.sleep(0.3)  # mid-stream
    commander.kill()
    t_kill = time.monotonic()
    deadline = t_kill + 5.0
    while not any(speed(m) < 1e-3 for _, m in probe.messages(JOINT_STATES, since=t_kill)):
        assert time.monotonic() < deadline, "the gripper never stopped"
        time.sleep(0.01)
    t_stop = next(t for t, m in probe.messages(JOINT_STATES, since=t_kill) if speed(m) < 1e-3)
    latency = t_stop - t_kill
    record_property("watchdog_stop_latency_s", round(latency, 4))
    print(f"watchdog stop latency (kill -> observed speed < 1 mm/s): {latency * 1000:.0f} ms")
    assert latency < 0.2


def test_object_poses_noisy_and_late_robot_poses_exact(procs: Starter, probe_on,
                                                       scene_file: Path) -> None:
    probe = probe_on(84)
    obj_topic = body_topic("object")
    probe.listen(PoseStamped, obj_topic)
    probe.listen(PoseStamped, TOOL_POSE)
    procs(bridge_cmd(scene_file, uncertainty="none", pose_noise_std=0.005, pose_latency_s=0.1),
          84, "bridge")
    probe.wait_for(obj_topic, count=100)
    wall_minus_mono = time.time() - time.monotonic()

    def ages_and_x(topic: str) -> tuple[float, float]:
        heard = probe.messages(topic)[-100:]
        ages = [t + wall_minus_mono - (m.header.stamp.sec + m.header.stamp.nanosec * 1e-9)
                for t, m in heard]
        return float(np.median(ages)), float(np.std([m.pose.position.x for _, m in heard]))

    (obj_age, obj_std), (tool_age, tool_std) = ages_and_x(obj_topic), ages_and_x(TOOL_POSE)
    print(f"object poses {obj_age * 1000:.0f} ms old, x std {obj_std * 1000:.1f} mm; "
          f"tool poses {tool_age * 1000:.0f} ms old")
    assert 0.09 < obj_age < 0.2 and 0.003 < obj_std < 0.007
    assert tool_age < 0.08 and tool_std < 1e-6


@pytest.mark.parametrize("params,needle", [
    ({"warp_drive": "true"}, "warp_drive"),
    ({"scene_file": "/nonexistent/scene.yaml"}, "scene_file"),
    ({"scene_file": "MALFORMED"}, "scene_file"),
    ({"uncertainty": "lots"}, "uncertainty"),
])
def test_bad_parameters_exit_nonzero_with_one_line(tmp_path: Path, scene_file: Path,
                                                   params: dict[str, str], needle: str) -> None:
    if params.get("scene_file") == "MALFORMED":
        bad = tmp_path / "bad.yaml"
        bad.write_text("task: push\ntable: {rects: [{center: [0, 0], size: [1, -1]}]}\n")
        params = {"scene_file": str(bad)}
    cmd = bridge_cmd(scene_file, **params)
    t0 = time.monotonic()
    done = subprocess.run(cmd, env=ros_env(85), capture_output=True, text=True, timeout=60)
    elapsed = time.monotonic() - t0
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, done.stderr
    assert len(lines) == 1 and needle in lines[0] and "parameter" in lines[0], done.stderr
    assert elapsed < 15.0


def test_clock_runs_four_times_faster(procs: Starter, probe_on, scene_file: Path) -> None:
    probe = probe_on(83)
    probe.listen(Clock, CLOCK, QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    probe.listen(PoseStamped, TOOL_POSE)
    procs(bridge_cmd(scene_file, real_time_factor=4.0), 83, "bridge")
    probe.wait_for(CLOCK, count=10)
    t0 = time.monotonic()
    time.sleep(2.0)
    ticks = probe.messages(CLOCK, since=t0)
    (w0, c0), (w1, c1) = ticks[0], ticks[-1]

    def sec(t) -> float:
        return t.sec + t.nanosec * 1e-9

    ratio = (sec(c1.clock) - sec(c0.clock)) / (w1 - w0)
    print(f"/clock advanced {ratio:.2f}x wall time over {w1 - w0:.2f} s")
    assert 3.4 < ratio < 4.6
    # stamped with sim time: against the /clock tick that arrived nearest to it (the last
    # of each topic can arrive apart, and 0.3 s of wall time is 1.2 s of sim time here)
    arrived, tool = probe.messages(TOOL_POSE)[-1]
    _, near = min(probe.messages(CLOCK), key=lambda tick: abs(tick[0] - arrived))
    assert abs(sec(tool.header.stamp) - sec(near.clock)) < 1.0


def _set_parameters(probe: Probe, **values: object) -> list[tuple[bool, str]]:
    """Set the bridge's parameters through its service: [(successful, reason)]."""
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter

    client = probe.node.create_client(SetParameters, "/tamp_sim_bridge/set_parameters")
    assert client.wait_for_service(timeout_sec=START_TIMEOUT_S)
    future = client.call_async(SetParameters.Request(parameters=[
        Parameter(name, value=value).to_parameter_msg() for name, value in values.items()]))
    deadline = time.monotonic() + 15.0
    while not future.done():
        assert time.monotonic() < deadline, "no answer from the bridge's parameter service"
        time.sleep(0.01)
    return [(r.successful, r.reason) for r in future.result().results]


def test_reset_loads_the_next_scene_and_refuses_what_it_cannot(procs: Starter, tmp_path: Path,
                                                               scene_file: Path) -> None:
    """Between the episodes of a batch the bridge takes a new scene_file and seed at run
    time: a bad file or another parameter is refused with the reason, and the bridge keeps
    its scene; a good one (here: clutter, more objects) is in force when the call returns."""
    probe = Probe(86)
    probe.listen(JointState, JOINT_STATES)
    procs(bridge_cmd(scene_file, uncertainty=0.075), 86, "bridge")
    probe.wait_for(JOINT_STATES)
    bad = tmp_path / "bad.yaml"
    bad.write_text("task: push-low\nobjects: 3\n")
    [(ok, reason)] = _set_parameters(probe, scene_file=str(bad))
    assert not ok and "scene_file" in reason, reason
    [(ok, reason)] = _set_parameters(probe, uncertainty=0.3)
    assert not ok and "set at start only" in reason, reason
    clutter = make_scene("clutter", 1)
    good = tmp_path / "clutter.yaml"
    good.write_text(clutter.to_yaml())
    for obj in clutter.objects:
        probe.listen(PoseStamped, body_topic(obj.name))
    t_set = time.monotonic()
    assert _set_parameters(probe, scene_file=str(good), seed=7) == [(True, "")] * 2
    for obj in clutter.objects:  # every object of the new scene, where the scene puts it
        probe.wait_for(body_topic(obj.name), timeout_s=10.0)
        _, msg = probe.messages(body_topic(obj.name), since=t_set)[0]
        assert math.dist((msg.pose.position.x, msg.pose.position.y), obj.pose[:2]) < 0.01
    _, state = probe.messages(JOINT_STATES)[-1]
    assert np.allclose(state.position[:3], clutter.gripper.pose, atol=1e-3)
    probe.close()


def test_a_burst_of_bad_commands_never_exceeds_the_limits(procs: Starter, probe_on,
                                                          scene_file: Path) -> None:
    """Input fuzz: 3 s of NaN, inf, huge, wrong-frame, future- and past-stamped, over-limit
    and good commands, as fast as they go. No command the bridge applies exceeds the
    limits (its exit line says the fastest); the simulated gripper's velocity servo, its
    target flipping direction thousands of times a second, overshoots them by up to 10%
    (measured: up to 4.8% linear, 7% yaw; a steady command: 2%, as above). The bridge
    lives on, and counts what it ignored and clamped."""
    probe = probe_on(87)
    probe.listen(JointState, JOINT_STATES)
    bridge = procs(bridge_cmd(scene_file, uncertainty="none"), 87, "bridge")
    pub = probe.node.create_publisher(TwistStamped, CMD_VEL, COMMAND_QOS)
    wait_matched(pub)
    probe.wait_for(JOINT_STATES)
    t0 = time.monotonic()
    sent = burst(pub, probe.node.get_clock(), MAX_LINEAR, 3.0)
    rate = sum(sent.values()) / (time.monotonic() - t0)
    time.sleep(0.3)
    states = [m for _, m in probe.messages(JOINT_STATES, since=t0)]
    fastest = max(math.hypot(m.velocity[0], m.velocity[1]) for m in states)
    yaw_rate = max(abs(m.velocity[2]) for m in states)
    assert bridge.poll() is None
    bridge.send_signal(signal.SIGINT)
    assert bridge.wait(timeout=10) == 0
    log = bridge.log_path.read_text()
    counts = exit_counts(log)
    print(f"{rate:.0f} commands/s {sent}; fastest {fastest:.4f} m/s, {yaw_rate:.3f} rad/s; "
          f"bridge: {counts}")
    applied = re.search(r"fastest applied ([\d.]+) m/s ([\d.]+) rad/s", log)
    assert applied, log
    assert float(applied[1]) <= MAX_LINEAR + 1e-9
    assert float(applied[2]) <= PlannerConfig.max_yaw_rate + 1e-9
    assert fastest <= 1.1 * MAX_LINEAR and yaw_rate <= 1.1 * PlannerConfig.max_yaw_rate
    assert counts["ignored"] > 0 and counts["clamped"] > 0
    assert counts["ignored"] + counts["clamped"] <= sum(sent.values())
