"""Tests of the UR5 driver (tamp_ur5_driver) against loopback protocol fakes.

The fakes (tests/fakes) run in this process and speak the real wire protocols on this
test run's own loopback address (`fakes._net.HOST`, 127.x.y.z): the real ur_rtde (in the
driver's arm worker process) talks to the fake UR controller, the real natnet client to
the fake Motive, the driver's Robotiq client to the fake URCap socket. The driver runs as
a subprocess on a ROS domain of its own (named 20-39 here; rostools.ros_domain) with
localhost-only discovery; an in-process probe node publishes commands and listens.

The calibration is deliberately non-trivial: the robot base is turned 90 degrees about z
and offset from the table, and Motive's frame is y-up, turned and offset.
"""

from __future__ import annotations

import json
import math
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from fakes._net import HOST
from fakes.cell import CellPhysics
from fakes.natnet_server import FakeNatNetServer
from fakes.robotiq import FakeRobotiq
from fakes.ur_controller import SPEED_STOP, SPEEDL, FakeURController, matrix_to_rotvec
from geometry_msgs.msg import PoseStamped, TwistStamped
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from crash import SIGNALS, child_pid, decode, still_from, wait_phase
from fuzz_msgs import burst
from rostools import START_TIMEOUT_S, Probe, Starter, bringup_domain, ros_env, wait_matched
from tamp_planner.ros.interface import (
    CMD_VEL,
    COMMAND_QOS,
    FRAME,
    GRIPPER_CMD,
    JOINT_STATES,
    RELIABLE_QOS,
    TOOL_POSE,
    body_topic,
    pose_msg_to_planar,
    twist_msg,
)
from tamp_planner.ros.priority import raise_priority
from tamp_planner.scenarios import make_scene
from tamp_planner.scene import Scene
from tamp_ur5_driver.calibration import (
    CalibrationError,
    RobotCalibration,
    load_calibration,
    parse_calibration,
)
from tamp_ur5_driver.kinematics import hold_error, speedl_vector, tool_state
from tamp_ur5_driver.limits import Shaper, clamp_speed, keep_in_workspace, slew
from tamp_ur5_driver.mocap import BodyPose, MocapStream
from tamp_ur5_driver.robotiq import opening, speed_register
from tamp_ur5_driver.runtime import Backoff, CaptureClock, Health

ROOT = Path(__file__).resolve().parents[2]
DRIVER = [sys.executable, "-m", "tamp_ur5_driver.driver_node"]
BRINGUP = [sys.executable, str(ROOT / "bringup_scripts" / "bringup.py")]
DIAGNOSTICS = "/ur5/diagnostics"
BASE_XYZ, BASE_YAW = np.array([0.15, -0.70, -0.05]), math.pi / 2  #: base pose in the table
MOCAP_XYZ, MOCAP_YAW = np.array([0.20, 0.10, 0.0]), 0.3  #: Motive frame in the table (y up)
TOOL_HEIGHT = 0.03
MAX_LINEAR, MAX_ANGULAR, MAX_ACCEL = 0.25, 1.0, 1.5


# --- frames, computed here independently of the driver ---------------------------------------
def rot_x(a: float) -> np.ndarray:
    return np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])


def rot_z(a: float) -> np.ndarray:
    return np.array([[math.cos(a), -math.sin(a), 0], [math.sin(a), math.cos(a), 0], [0, 0, 1]])


R_TABLE_BASE = rot_z(BASE_YAW)  #: base axes in the table frame
R_TABLE_MOCAP = rot_z(MOCAP_YAW) @ rot_x(math.pi / 2)  #: Motive's y-up axes in the table


def base_tcp_pose(x: float, y: float, yaw: float) -> tuple[float, ...]:
    """UR pose (base frame) of the TCP at (x, y, yaw) in the table, at the tool height,
    z axis down."""
    r_table = rot_z(yaw) @ rot_x(math.pi)
    r_base = R_TABLE_BASE.T @ r_table
    p_base = R_TABLE_BASE.T @ (np.array([x, y, TOOL_HEIGHT]) - BASE_XYZ)
    return (*p_base.tolist(), *matrix_to_rotvec(r_base).tolist())


def table_of_base(p) -> np.ndarray:
    """A base-frame point in the table frame."""
    return R_TABLE_BASE @ np.asarray(p[:3]) + BASE_XYZ


def mocap_body(x: float, y: float, z: float, yaw: float) -> tuple[tuple, tuple]:
    """(position, quaternion x y z w) in Motive's frame of a body at (x, y, z, yaw) in the
    table frame."""
    p = R_TABLE_MOCAP.T @ (np.array([x, y, z]) - MOCAP_XYZ)
    r = R_TABLE_MOCAP.T @ rot_z(yaw)
    w = math.sqrt(max(0.0, 1 + np.trace(r))) / 2
    q = ((r[2, 1] - r[1, 2]) / (4 * w), (r[0, 2] - r[2, 0]) / (4 * w),
         (r[1, 0] - r[0, 1]) / (4 * w), w)
    return tuple(p.tolist()), q


# --- fixtures --------------------------------------------------------------------------------
CALIBRATION = {
    "base_in_table": {"xyz": BASE_XYZ.tolist(), "rpy": [0.0, 0.0, BASE_YAW]},
    "mocap_in_table": {"xyz": MOCAP_XYZ.tolist(), "rpy": [math.pi / 2, 0.0, MOCAP_YAW]},
    "tool": {"height": TOOL_HEIGHT},
    "limits": {"max_linear_speed": MAX_LINEAR, "max_angular_speed": MAX_ANGULAR,
               "max_linear_acceleration": MAX_ACCEL, "max_angular_acceleration": 6.0,
               "workspace": {"x": [-0.5, 0.5], "y": [-0.45, 0.45]},
               "max_finger_speed": 0.05, "stop_deceleration": 3.0},
    # 4 Hz rather than the usual 10: this shared 2-core machine can starve the driver for
    # over 100 ms while the planner starts, and a tripped watchdog means a reconnection
    "robot": {"watchdog_hz": 4.0},
}


@pytest.fixture
def scene() -> Scene:
    """push-low seed 0: one object named `object`, the gripper behind it."""
    return make_scene("push-low", 0)


@pytest.fixture
def files(tmp_path: Path, scene: Scene) -> dict[str, Path]:
    """The scene and the calibration as files."""
    (tmp_path / "scene.yaml").write_text(scene.to_yaml())
    (tmp_path / "calibration.yaml").write_text(yaml.safe_dump(CALIBRATION))
    return {"scene": tmp_path / "scene.yaml", "calibration": tmp_path / "calibration.yaml"}


@pytest.fixture
def cell(scene: Scene):
    """The fake controller (TCP at the scene's gripper start), gripper and Motive (the
    scene's objects at their start poses)."""
    gx, gy, gyaw = scene.gripper.pose
    bodies = {o.name: mocap_body(*o.pose[:2], o.half_height, o.pose[2]) for o in scene.objects}
    with FakeURController(pose=base_tcp_pose(gx, gy, gyaw)) as ur, FakeRobotiq() as grip, \
            FakeNatNetServer(bodies, latency_s=0.02) as motive:
        yield ur, grip, motive


def driver_cmd(files: dict[str, Path], **override: object) -> list[str]:
    params = {"robot_ip": HOST, "mocap_server": HOST,
              "scene_file": files["scene"], "calibration_file": files["calibration"], **override}
    args = ["--ros-args"]
    for name, value in params.items():
        args += ["-p", f"{name}:={value}"]
    return DRIVER + args


def diagnostics(probe: Probe, part: str, since: float = -math.inf) -> list[tuple[float, int, str,
                                                                              dict]]:
    """(arrival, level, message, values) of one part's statuses on /ur5/diagnostics."""
    out = []
    for t, msg in probe.messages(DIAGNOSTICS, since):
        for s in msg.status:
            if s.name.endswith("/" + part):
                out.append((t, s.level[0], s.message, {kv.key: kv.value for kv in s.values}))
    return out


def wait_until(predicate, what: str, timeout_s: float = START_TIMEOUT_S) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.01)


def granted_niceness() -> int:
    """The niceness a fresh thread of this machine gets from raise_priority."""
    got: list[int] = []
    thread = threading.Thread(target=lambda: got.append(raise_priority()))
    thread.start()
    thread.join()
    return got[0]


def start(procs: Starter, probe_on, files, domain: int, **override):
    """The driver on `domain` and a probe listening to its outputs, once it is ready."""
    probe = probe_on(domain)
    probe.listen(DiagnosticArray, DIAGNOSTICS, RELIABLE_QOS)
    probe.listen(PoseStamped, TOOL_POSE)
    probe.listen(JointState, JOINT_STATES)
    driver = procs(driver_cmd(files, **override), domain, "driver")
    wait_until(lambda: any(lvl == 0 for _, lvl, _, _ in diagnostics(probe, "arm")),
               "the arm to be ready")
    return probe, driver


def stream(probe: Probe, twist: tuple[float, float, float], seconds: float,
           rate_hz: float = 50.0) -> float:
    """Publish a twist on /tamp/cmd_vel for `seconds`; returns the monotonic time of the
    last message."""
    pub = getattr(probe, "cmd_pub", None)
    if pub is None:
        pub = probe.cmd_pub = probe.node.create_publisher(TwistStamped, CMD_VEL, COMMAND_QOS)
        wait_matched(pub)
    t0 = time.monotonic()
    k, last = 0, t0
    while time.monotonic() - t0 < seconds:
        pub.publish(twist_msg(*twist, probe.node.get_clock().now().to_msg()))
        last = time.monotonic()
        k += 1
        time.sleep(max(0.0, t0 + k / rate_hz - time.monotonic()))
    return last


# --- ROS-free parts --------------------------------------------------------------------------
EXAMPLE = ROOT / "tamp_ur5_driver" / "config" / "calibration.example.yaml"


def test_example_calibration_loads_and_bad_fields_are_named() -> None:
    cal = load_calibration(str(EXAMPLE))
    assert cal.limits.workspace == (-0.45, 0.45, -0.35, 0.35) and cal.gripper.port == 63352
    good = yaml.safe_load(EXAMPLE.read_text())
    cases = [
        (lambda c: c.pop("limits"), "limits"),
        (lambda c: c.update(extra={}), "extra"),
        (lambda c: c["base_in_table"].update(rpy=[0, 0]), "base_in_table.rpy"),
        (lambda c: c["limits"].update(max_angular_speed=-1), "limits.max_angular_speed"),
        (lambda c: c["limits"].update(max_linear_speed=True), "limits.max_linear_speed"),
        (lambda c: c["limits"]["workspace"].update(y=[1, 1]), "limits.workspace.y"),
        (lambda c: c["gripper"].update(force=300), "gripper.force"),
        (lambda c: c["mocap"].update(bodies="object"), "mocap.bodies"),
        (lambda c: c["tool"].pop("height"), "tool.height"),
    ]
    for edit, field in cases:
        bad = yaml.safe_load(yaml.safe_dump(good))
        edit(bad)
        with pytest.raises(CalibrationError) as err:
            parse_calibration(bad)
        assert err.value.field == field, (field, str(err.value))


def test_limits_clamp_keep_direction_box_and_slew() -> None:
    limits = load_calibration(str(EXAMPLE)).limits  # 0.3 m/s, 1 rad/s, 1 m/s^2, 4 rad/s^2
    (vx, vy, wz), clamped = clamp_speed((3.0, 4.0, -9.0), limits)
    assert clamped and math.isclose(math.hypot(vx, vy), 0.3) and math.isclose(vy / vx, 4 / 3)
    assert wz == -1.0 and clamp_speed((0.1, 0.0, 0.5), limits) == ((0.1, 0.0, 0.5), False)
    # 0.3 m/s towards the +x edge 4 cm away: braking takes 4.5 cm, so x is stopped
    assert keep_in_workspace((0.3, 0.1, 0.0), (0.41, 0.0), limits, 0.008) == ((0.0, 0.1, 0.0),
                                                                              True)
    assert keep_in_workspace((-0.3, 0.0, 0.0), (0.6, 0.0), limits, 0.008)[1] is False  # back in
    out, cut = slew((0.3, 0.0, 4.0), (0.0, 0.0, 0.0), limits, 0.01)
    assert cut and np.allclose(out, (0.01, 0.0, 0.04))
    shaper = Shaper(limits, 0.008)
    for _ in range(50):  # one over-limit command held for 50 cycles counts once
        shaper.shape((1.0, 0.0, 0.0), (0.0, 0.0), command_id=7)
    assert shaper.counters.clamped == 1 and math.isclose(shaper.previous[0], 0.3)


def test_tool_pose_and_speedl_in_a_turned_and_offset_base() -> None:
    cal = parse_calibration(CALIBRATION)
    pose = base_tcp_pose(0.1, -0.2, 0.4)
    tool = tool_state(cal, pose, [0.0] * 6)
    assert np.allclose([tool.x, tool.y, tool.z, tool.yaw, tool.tilt],
                       [0.1, -0.2, TOOL_HEIGHT, 0.4, 0.0], atol=1e-9)
    assert hold_error(cal, tool) is None
    xd = speedl_vector(cal, (0.2, -0.1, 0.5), tool)
    assert np.allclose(xd, [*(R_TABLE_BASE.T @ [0.2, -0.1, 0]), 0, 0, 0.5], atol=1e-12)
    low = tool_state(cal, [*pose[:2], pose[2] - 0.005, *pose[3:]], [0.0] * 6)
    assert speedl_vector(cal, (0, 0, 0), low)[2] > 0  # below the height: corrected upwards
    too_low = tool_state(cal, [*pose[:2], pose[2] - 0.05, *pose[3:]], [0.0] * 6)
    assert "tool height" in hold_error(cal, too_low)
    moving = tool_state(cal, pose, [*(R_TABLE_BASE.T @ [0.1, 0.2, 0]), 0, 0, -0.3])
    assert np.allclose(moving.velocity, (0.1, 0.2, -0.3))


def test_capture_clock_stamps_the_capture_not_the_arrival() -> None:
    rng = np.random.default_rng(0)
    clock, offset, errors = CaptureClock(window_s=5.0), 1.7e9, []
    for k in range(600):  # 5 s at 120 Hz: 20 ms processing, 0.2-3 ms transport
        capture = k / 120
        arrival = offset + capture + 0.020 + rng.uniform(0.0002, 0.003)
        errors.append(clock.stamp(capture, arrival, latency_s=0.020) - (offset + capture))
    assert max(errors[60:]) < 0.0005 and min(errors) > 0.0
    assert abs(clock.stamp(0.0, offset + 1.0) - (offset + 1.0)) < 1e-9  # source restarted


def test_frames_before_motives_server_info_are_a_failed_connect_not_a_dead_stream() -> None:
    """Motive loses the answer to the first connect but subscribes the client on its
    keep-alives, so frames come before any server info (as when Motive came back while the
    driver reconnected): natnet's parser raises TypeError out of connect(). The stream
    counts it a failed attempt, reconnects, and the body's poses come out."""
    cal = parse_calibration(CALIBRATION)
    poses: list[BodyPose] = []
    health = Health("mocap")
    stop = threading.Event()
    with FakeNatNetServer({"object": mocap_body(0.1, 0.05, 0.03, 0.2)}) as motive:
        motive.lose_connects = 1
        stream = MocapStream(HOST, cal.mocap, cal.table_from_mocap, poses.append, health,
                             lambda: None)
        thread = threading.Thread(target=stream.run, args=(stop,), daemon=True)
        thread.start()
        try:
            wait_until(lambda: len(poses) >= 10, "poses after the lost connect", 10.0)
        finally:
            stop.set()
            thread.join(timeout=5.0)
    assert motive.lose_connects == 0 and health.snapshot()[1] == "streaming"
    assert poses[-1].name == "object"
    assert np.allclose(poses[-1].position, (0.1, 0.05, 0.03), atol=1e-6)


def test_robotiq_register_mappings_and_backoff() -> None:
    g = load_calibration(str(EXAMPLE)).gripper  # 0.0425 m per finger, 0.01-0.075 m/s
    assert opening(0, g) == 0.0425 and opening(255, g) == 0.0 and opening(300, g) == 0.0
    assert speed_register(0.0, g) == 0 and speed_register(0.075, g) == 255
    assert speed_register(1.0, g) == 255
    backoff = Backoff(0.25, 2.0)
    assert [backoff.next_delay() for _ in range(5)] == [0.25, 0.5, 1.0, 2.0, 2.0]
    backoff.reset()
    assert backoff.next_delay() == 0.25


# --- the node against the fakes -------------------------------------------------------------
def test_velocity_command_arrives_as_speedl_in_the_base_frame(procs, probe_on, files, cell,
                                                               scene) -> None:
    ur, _, _ = cell
    probe, _ = start(procs, probe_on, files, 20)
    probe.wait_for(TOOL_POSE)
    x, y, yaw = pose_msg_to_planar(probe.messages(TOOL_POSE)[-1][1])
    assert np.allclose([x, y, yaw], scene.gripper.pose, atol=1e-6), (x, y, yaw)
    t0 = time.monotonic()
    last = stream(probe, (0.1, 0.05, 0.3), 1.0)
    # the speedLs while the stream was live: once it ends, the watchdog brakes (and a test
    # thread starved under load may read the events only after that)
    cmds = [e for e in ur.events_of("command", t0) if e.data[0] == SPEEDL and e.t <= last]
    period = np.median(np.diff([e.t for e in cmds]))
    assert 0.006 < period < 0.010, period  # the controller's 125 Hz, not the topic's 50 Hz
    xd = np.array(cmds[-1].data[1][:6])
    expected = np.concatenate([R_TABLE_BASE.T @ [0.1, 0.05, 0.0], R_TABLE_BASE.T @ [0, 0, 0.3]])
    print(f"last speedL {np.round(xd, 4)}, expected {np.round(expected, 4)}")
    assert np.allclose(xd, expected, atol=2e-3)
    assert cmds[-1].data[1][6] == MAX_ACCEL  # speedL's acceleration
    moved = table_of_base(ur.tool_pose()) - np.array([*scene.gripper.pose[:2], TOOL_HEIGHT])
    assert moved[0] > 0.05 and moved[1] > 0.02 and abs(moved[2]) < 1e-3, moved


def stop_driver(driver: subprocess.Popen) -> str:
    """SIGINT the driver; it must exit 0. Returns its log."""
    driver.send_signal(signal.SIGINT)
    assert driver.wait(timeout=20) == 0, driver.log_path.read_text()
    return driver.log_path.read_text()


def exit_counts(log: str) -> dict[str, int]:
    """The counts of the driver's exit line ("stopped: N commands clamped, M ignored, ...")."""
    found = re.search(r"stopped: (\d+) commands clamped, (\d+) ignored", log)
    assert found, log
    return {"clamped": int(found[1]), "ignored": int(found[2])}


def test_silence_brings_speed_stop_within_0_2_s(procs, probe_on, files, cell,
                                                record_property) -> None:
    ur, _, _ = cell
    probe, driver = start(procs, probe_on, files, 21)
    last = stream(probe, (0.0, 0.15, 0.0), 0.6)
    ur.wait_for(lambda: ur.events_of("command", last) and any(
        e.data[0] == SPEED_STOP for e in ur.events_of("command", last)), 2.0, "speedStop")
    t_stop = next(e.t for e in ur.events_of("command", last) if e.data[0] == SPEED_STOP)
    ur.wait_for(lambda: not np.any(ur.tool_velocity()), 2.0, "the tool at rest")
    t_rest = time.monotonic()
    latency = t_stop - last
    record_property("speedstop_latency_s", round(latency, 4))
    print(f"last command -> speedStop at the controller: {latency * 1000:.0f} ms "
          f"(tool at rest {1000 * (t_rest - last):.0f} ms after the last command)")
    assert 0.09 < latency < 0.2
    speedl_after = [e for e in ur.events_of("command", t_stop + 0.05) if e.data[0] == SPEEDL]
    assert not speedl_after
    assert exit_counts(stop_driver(driver))["clamped"] == 0


def test_over_limit_command_is_clamped_and_counted(procs, probe_on, files, cell) -> None:
    ur, _, _ = cell
    probe, driver = start(procs, probe_on, files, 22)
    t0 = time.monotonic()
    stream(probe, (3.0, 4.0, 9.0), 0.8)
    cmds = [e.data[1] for e in ur.events_of("command", t0) if e.data[0] == SPEEDL]
    linear = max(math.hypot(*xd[:2]) for xd in cmds)
    angular = max(abs(xd[5]) for xd in cmds)
    print(f"fastest speedL: {linear:.4f} m/s, {angular:.4f} rad/s; limits {MAX_LINEAR}, "
          f"{MAX_ANGULAR}")
    assert MAX_LINEAR * 0.99 < linear <= MAX_LINEAR + 1e-9
    assert MAX_ANGULAR * 0.99 < angular <= MAX_ANGULAR + 1e-9
    direction = R_TABLE_BASE @ np.array([*cmds[-1][:2], 0.0])  # back in the table frame
    assert math.isclose(direction[1] / direction[0], 4 / 3, rel_tol=1e-3)
    steps = [math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in zip(cmds, cmds[1:], strict=False)]
    assert max(steps) <= MAX_ACCEL * 0.008 * 1.01  # the acceleration limit, per 8 ms cycle
    wait_until(lambda: int(diagnostics(probe, "arm")[-1][3].get("clamped", 0)) >= 1,
               "the clamped command in the diagnostics", 5.0)
    _, _, _, values = diagnostics(probe, "arm")[-1]
    print(f"diagnostics: {values}")
    assert int(values["accel_limited"]) > 0
    # the loops that stop the robot run at the niceness this machine grants (-10 with
    # CAP_SYS_NICE), as does the gripper's
    assert int(values["nice"]) == granted_niceness()
    assert int(diagnostics(probe, "gripper")[-1][3]["nice"]) == granted_niceness()
    assert exit_counts(stop_driver(driver))["clamped"] >= 1


def test_a_burst_of_bad_commands_never_exceeds_the_limits(procs, probe_on, files,
                                                          cell) -> None:
    """Input fuzz: 3 s of NaN, inf, huge, wrong-frame, future- and past-stamped, over-limit
    and good commands on /tamp/cmd_vel, as fast as they go. Every speedL the controller
    gets is within the limits (and its acceleration limit), the driver lives on, and it
    counts what it ignored and clamped."""
    ur, _, _ = cell
    probe, driver = start(procs, probe_on, files, 31)
    pub = probe.node.create_publisher(TwistStamped, CMD_VEL, COMMAND_QOS)
    wait_matched(pub)
    t0 = time.monotonic()
    sent = burst(pub, probe.node.get_clock(), MAX_LINEAR, 3.0)
    rate = sum(sent.values()) / (time.monotonic() - t0)
    time.sleep(0.3)
    cmds = [e.data[1] for e in ur.events_of("command", t0) if e.data[0] == SPEEDL]
    linear = max(math.hypot(*xd[:2]) for xd in cmds)
    angular = max(abs(xd[5]) for xd in cmds)
    assert driver.poll() is None
    counts = exit_counts(stop_driver(driver))
    print(f"{rate:.0f} commands/s {sent}; fastest speedL {linear:.4f} m/s, {angular:.4f} "
          f"rad/s; driver: {counts}")
    assert linear <= MAX_LINEAR + 1e-9 and angular <= MAX_ANGULAR + 1e-9
    # the acceleration limit, per 8 ms cycle, between speedLs with no speedStop between
    # them (a stop, on a silence of the starved publisher, starts the ramp again from 0)
    steps, last = [], None
    for e in ur.events_of("command", t0):
        if e.data[0] == SPEED_STOP:
            last = None
        elif e.data[0] == SPEEDL:
            if last is not None:
                steps.append(math.hypot(e.data[1][0] - last[0], e.data[1][1] - last[1]))
            last = e.data[1]
    assert max(steps) <= MAX_ACCEL * 0.008 * 1.01
    assert counts["ignored"] > 0 and counts["clamped"] > 0


class Streamer:
    """Publishes a twist on /tamp/cmd_vel at 50 Hz in a thread until stop()."""

    def __init__(self, probe: Probe, twist: tuple[float, float, float]) -> None:
        self.probe, self.twist = probe, twist
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            stream(self.probe, self.twist, 0.1)

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)


def test_dropped_connection_stops_reports_and_reconnects(procs, probe_on, files, cell,
                                                         record_property) -> None:
    ur, _, _ = cell
    probe, driver = start(procs, probe_on, files, 23)
    streamer = Streamer(probe, (0.05, 0.0, 0.0))
    try:
        ur.wait_for(lambda: np.linalg.norm(ur.tool_velocity()[:3]) > 0.04, 5.0, "motion")
        t_drop = time.monotonic()
        ur.drop_connections(refuse_s=1.0)
        ur.wait_for(lambda: not np.any(ur.tool_velocity()), 1.0, "the tool to stop")
        t_still = time.monotonic()
        assert ur.events_of("watchdog_fired", t_drop)  # the armed RTDE watchdog stopped it
        wait_until(lambda: any(lvl == 2 and "connection lost" in msg for _, lvl, msg, _ in
                               diagnostics(probe, "arm", t_drop)), "the error report", 2.0)
        t_error = next(t for t, lvl, _, _ in diagnostics(probe, "arm", t_drop) if lvl == 2)
        ur.wait_for(lambda: ur.events_of("program_started", t_drop), 15.0, "a reconnection")
        t_listen = ur.events_of("listening", t_drop)[0].t
        t_back = ur.events_of("program_started", t_drop)[0].t
        wait_until(lambda: any(lvl == 0 for _, lvl, _, _ in diagnostics(probe, "arm", t_back)),
                   "the arm ready again", 5.0)
        ur.wait_for(lambda: any(e.data[0] == SPEEDL for e in ur.events_of("command", t_back)),
                    2.0, "speedL after the reconnection")
    finally:
        streamer.stop()
    print(f"drop -> tool still {1000 * (t_still - t_drop):.0f} ms, -> error reported "
          f"{1000 * (t_error - t_drop):.0f} ms; controller listening again -> reconnected "
          f"(script running) {1000 * (t_back - t_listen):.0f} ms")
    record_property("reconnect_s", round(t_back - t_listen, 3))
    assert driver.poll() is None
    _, _, _, values = diagnostics(probe, "arm")[-1]
    assert int(values["reconnects"]) >= 1  # more if this busy machine starved the driver
    assert re.search(r"[1-9]\d* robot reconnections", stop_driver(driver))


def children(pid: int) -> list[str]:
    """The PIDs of a process's children."""
    return subprocess.run(["pgrep", "-P", str(pid)], capture_output=True,
                          text=True).stdout.split()


def alive(pid: str) -> bool:
    """Whether a process still runs. A zombie has exited: an orphan stays one until PID 1
    reaps it, which can take seconds (up to 2 s on these machines)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] not in ("Z", "X")


def test_driver_killed_mid_motion_the_rtde_watchdog_stops_the_robot(procs, probe_on, files,
                                                                     cell,
                                                                     record_property) -> None:
    ur, _, _ = cell
    probe, driver = start(procs, probe_on, files, 29)
    streamer = Streamer(probe, (0.05, 0.0, 0.0))
    try:
        ur.wait_for(lambda: np.linalg.norm(ur.tool_velocity()[:3]) > 0.04, 5.0, "motion")
        workers = children(driver.pid)
        assert len(workers) == 1, workers  # the ur_rtde worker process, driving the tool
        t_kill = time.monotonic()
        driver.kill()
        # the watchdog's own event, not just a still tool: a speedStop the driver sent
        # before it died would stop the tool too
        ur.wait_for(lambda: ur.events_of("watchdog_fired", t_kill), 2.0,
                    "the RTDE watchdog to fire")
        ur.wait_for(lambda: not np.any(ur.tool_velocity()), 2.0, "the tool to stop")
    finally:
        streamer.stop()
    fired = ur.events_of("watchdog_fired", t_kill)[0]
    last = max(e.t for e in ur.events_of("command") if e.t <= fired.t)
    timing = (f"watchdog stop {1000 * (fired.t - t_kill):.0f} ms after the SIGKILL, last "
              f"command {1000 * (last - t_kill):+.0f} ms, no input for "
              f"{1000 * fired.data[0]:.0f} ms")
    print(timing)
    record_property("rtde_watchdog_stop_s", round(fired.t - t_kill, 4))
    assert fired.t - t_kill < 1.0 / CALIBRATION["robot"]["watchdog_hz"] + 0.1, timing
    wait_until(lambda: not alive(workers[0]), "the worker to die with the driver", 5.0)


def test_natnet_frames_come_out_as_poses_in_the_table_frame(procs, probe_on, files, cell,
                                                            scene) -> None:
    _, _, motive = cell
    probe, _ = start(procs, probe_on, files, 24)
    topic = body_topic("object")
    probe.listen(PoseStamped, topic)
    probe.wait_for(topic, count=60)
    t0 = time.monotonic()
    time.sleep(1.0)
    heard = probe.messages(topic, t0)
    rate = len(heard) / (time.monotonic() - t0)
    obj = scene.objects[0]
    _, msg = heard[-1]
    p = msg.pose.position
    assert msg.header.frame_id == FRAME
    assert np.allclose([p.x, p.y, p.z], [*obj.pose[:2], obj.half_height], atol=1e-5)
    assert math.isclose(pose_msg_to_planar(msg)[2], obj.pose[2], abs_tol=1e-5)
    captures = np.array([c for _, c in motive.frames])
    wall_minus_mono = time.time() - time.monotonic()
    errors, ages, stamped = [], [], []
    for arrival, m in heard:
        stamp = m.header.stamp.sec + m.header.stamp.nanosec * 1e-9
        errors.append(np.min(np.abs(captures - stamp)))
        ages.append(arrival + wall_minus_mono - stamp)
        stamped.append(stamp)
    # every frame Motive sent between the first and the last pose heard came out as a pose
    # (the rate follows Motive's, which falls below 120 Hz on a loaded machine)
    stamps = sorted(set(stamped))
    # (a stamp is within 0.3 ms of its capture time here; frames are 8.3 ms apart)
    sent = np.count_nonzero((captures >= stamps[0] - 1e-3) & (captures <= stamps[-1] + 1e-3))
    print(f"{rate:.0f} poses/s, {len(stamps)} of the {sent} frames sent meanwhile; stamp - "
          f"capture time: max {1000 * max(errors):.2f} ms; arrival - stamp: median "
          f"{1000 * np.median(ages):.1f} ms (Motive latency 20 ms)")
    assert len(stamps) == len(heard) and len(stamps) >= max(0.95 * sent, 20)
    assert max(errors) < 0.003 and np.median(ages) > 0.018
    # Motive goes silent for a second: reported, then streaming again
    t_off = time.monotonic()
    motive.paused = True
    wait_until(lambda: any(lvl == 2 for _, lvl, _, _ in diagnostics(probe, "mocap", t_off)),
               "the motion-capture error", 3.0)
    motive.paused = False
    t_on = time.monotonic()
    probe.wait_for(topic, count=len(probe.messages(topic)) + 10, timeout_s=10.0)
    wait_until(lambda: any(lvl == 0 for _, lvl, _, _ in diagnostics(probe, "mocap", t_on)),
               "motion capture back", 5.0)
    print(f"motion capture back {1000 * (probe.messages(topic, t_on)[0][0] - t_on):.0f} ms "
          f"after Motive resumed")


def test_protective_stop_is_reported_and_ends_the_run(procs, probe_on, files, cell) -> None:
    ur, _, _ = cell
    probe, driver = start(procs, probe_on, files, 25)
    streamer = Streamer(probe, (0.05, 0.0, 0.0))
    try:
        ur.wait_for(lambda: np.linalg.norm(ur.tool_velocity()[:3]) > 0.04, 5.0, "motion")
        t_stop = time.monotonic()
        ur.protective_stop()
        assert driver.wait(timeout=10) == 1, driver.log_path.read_text()
    finally:
        streamer.stop()
    errors = [(msg, v) for _, lvl, msg, v in diagnostics(probe, "arm", t_stop) if lvl == 2]
    assert errors and "PROTECTIVE_STOP" in errors[-1][0], errors
    assert errors[-1][1]["protective_stop"] == "True"
    late = [e for e in ur.events_of("command", t_stop + 0.05) if e.data[0] == SPEEDL]
    assert not late
    assert "arm fault, stopping the run" in driver.log_path.read_text()


def test_gripper_command_drives_the_robotiq_and_fingers_are_published(procs, probe_on, files,
                                                                     cell,
                                                                     record_property) -> None:
    _, grip, _ = cell
    probe, driver = start(procs, probe_on, files, 26)
    pub = probe.node.create_publisher(Float64, GRIPPER_CMD, COMMAND_QOS)
    wait_matched(pub)
    wait_until(lambda: grip.registers["STA"] == 3, "the gripper activated", 5.0)
    probe.wait_for(JOINT_STATES)
    wait_until(lambda: math.isfinite(probe.messages(JOINT_STATES)[-1][1].position[3]),
               "the finger position", 5.0)
    opening0 = probe.messages(JOINT_STATES)[-1][1].position[3]
    t0 = time.monotonic()
    for _ in range(20):  # closing at 1 m/s for 0.4 s: clamped to 0.05 m/s per finger
        pub.publish(Float64(data=-1.0))
        time.sleep(0.02)
    t1 = time.monotonic()
    moves = [v for t, v in grip.sets if t0 <= t < t1 and "PRE" in v]
    assert moves and moves[0]["PRE"] == 255 and moves[0]["GTO"] == 1, grip.sets
    assert moves[0]["SPE"] == round(255 * (0.05 - 0.01) / (0.075 - 0.01))
    # silence: hold where it is, short of closed (fully closed 0.45 s after t1)
    while not [v for t, v in grip.sets if t >= t1 and "PRE" in v]:
        assert time.monotonic() < t1 + 0.45, (f"no hold after silence: {grip.sets}\n"
                                              f"{driver.log_path.read_text()}")
        time.sleep(0.01)
    t_hold, hold = next((t, v) for t, v in grip.sets if t >= t1 and "PRE" in v)
    record_property("gripper_hold_latency_s", round(t_hold - t1, 4))
    print(f"last gripper command -> hold at the gripper: {1000 * (t_hold - t1):.0f} ms")
    assert 0 < hold["PRE"] < 255, grip.sets
    time.sleep(0.2)  # and it stays held: no further motion request
    held = [v for t, v in grip.sets if t >= t1 and "PRE" in v]
    assert held[-1]["PRE"] == hold["PRE"], grip.sets
    opening1 = probe.messages(JOINT_STATES)[-1][1].position[3]
    print(f"fingers {opening0:.4f} m -> {opening1:.4f} m, held at POS {held[-1]['PRE']}")
    assert math.isclose(opening0, 0.0425, abs_tol=1e-4) and opening1 < opening0 - 0.01
    wait_until(lambda: int(diagnostics(probe, "gripper")[-1][3]["clamped_commands"]) >= 15,
               "the clamped gripper commands counted", 3.0)  # 20 sent, a few may be merged
    t_drop = time.monotonic()  # the URCap socket drops: reported, reconnected
    grip.drop_connections()
    wait_until(lambda: any(lvl == 2 for _, lvl, _, _ in diagnostics(probe, "gripper", t_drop)),
               "the gripper error", 3.0)
    wait_until(lambda: any(lvl == 0 for _, lvl, _, _ in diagnostics(probe, "gripper", t_drop)),
               "the gripper back", 5.0)
    stop_driver(driver)


def test_unknown_parameter_exits_2_with_one_line(files) -> None:
    done = subprocess.run(driver_cmd(files, warp_drive="true"), env=ros_env(27),
                          capture_output=True, text=True, timeout=60)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and "'warp_drive'" in lines[0], done.stderr


@pytest.mark.parametrize("edit,needle", [
    (lambda c: c["limits"].pop("max_linear_speed"), "limits.max_linear_speed"),
    (lambda c: c["limits"]["workspace"].update(x=[0.5, -0.5]), "limits.workspace.x"),
    (lambda c: c["tool"].update(hieght=0.1), "tool.hieght"),
])
def test_bad_calibration_exits_2_naming_the_field(files, edit, needle) -> None:
    bad = yaml.safe_load(files["calibration"].read_text())
    edit(bad)
    files["calibration"].write_text(yaml.safe_dump(bad))
    done = subprocess.run(driver_cmd(files), env=ros_env(27), capture_output=True, text=True,
                          timeout=60)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, done.stderr
    assert len(lines) == 1 and needle in lines[0] and "calibration_file" in lines[0], lines


@pytest.fixture
def physics(cell, scene: Scene):
    """The cell's physics: the fake tool pushes a MuJoCo copy of the scene, whose objects
    fake Motive serves where they are."""
    ur, _, motive = cell
    with CellPhysics(ur, motive, scene, parse_calibration(CALIBRATION)) as sim:
        yield sim


def test_bringup_ur5_runs_the_planner_against_the_fakes(tmp_path, files, cell, physics,
                                                        scene) -> None:
    """bringup --robot ur5 (recorder, driver, real planner node) against the fakes, a whole
    push-low episode: the controller integrates speedL into its tool, the cell's physics
    pushes the object with it and Motive serves the object where it is."""
    ur, _, _ = cell
    mcap = tmp_path / "run.mcap"
    proc = subprocess.Popen(BRINGUP + [
        "--robot", "ur5", "--robot-ip", HOST, "--mocap-server", HOST,
        "--calibration", str(files["calibration"]), "--scene", str(files["scene"]),
        "--scenario", "push-low", "--planner", "tampc", "--domain", bringup_domain(28),
        "--record", str(mcap), "--timeout", "50", "--json"], env=ros_env(28),
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    t0 = time.monotonic()
    try:
        probe = Probe(28)
        probe.listen(DiagnosticArray, DIAGNOSTICS, RELIABLE_QOS)
        out, _ = proc.communicate(timeout=75)
        errors = [(round(t - t0, 2), msg) for t, lvl, msg, _ in diagnostics(probe, "arm") if lvl]
        probe.close()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    wall = time.monotonic() - t0
    speedl = [e.data[1] for e in ur.events_of("command", t0) if e.data[0] == SPEEDL]
    fastest = max((math.hypot(*xd[:2]) for xd in speedl), default=0.0)
    moved = table_of_base(ur.tool_pose()) - table_of_base(base_tcp_pose(*scene.gripper.pose))
    obj = physics.object_pose("object")
    to_goal = math.dist(obj[:2], scene.goal.center)
    pushed = math.dist(obj[:2], scene.objects[0].pose[:2])
    gaps = [e.data[0] for e in ur.events_of("input_gap", t0)]
    fired = [(round(e.t - t0, 2), round(e.data[0], 3)) for e in ur.events_of("watchdog_fired", t0)]
    stopped = [round(e.t - t0, 2) for e in ur.events_of("program_stopped", t0)]
    print(f"arm warnings and errors: {errors}; RTDE input gaps over 50 ms: {len(gaps)}, "
          f"largest {max(gaps, default=0.0) * 1e3:.0f} ms; watchdog fired (t, late s) "
          f"{fired}; script stopped at {stopped}")
    print(f"bringup ran {wall:.1f} s; {len(speedl)} speedL, fastest {fastest:.3f} m/s; tool "
          f"moved {np.round(moved, 3)} m; object pushed {pushed:.3f} m to {np.round(obj, 3)}, "
          f"{to_goal:.3f} m from the goal (radius {scene.goal.radius}); physics "
          f"{physics.steps} steps, {physics.slipped_s:.2f} s slipped")
    assert proc.returncode == 0, out
    summary = json.loads(out.strip().splitlines()[-1])
    assert summary["success"] and summary["robot"] == "ur5" and summary["n_actions"] >= 1, out
    assert fastest <= MAX_LINEAR + 1e-9 and np.linalg.norm(moved[:2]) > 0.005
    assert pushed > 0.05 and to_goal < scene.goal.radius  # the physics' success too
    topics = mcap_counts(mcap)  # the driver's topics are recorded with the planner's
    for topic in (TOOL_POSE, JOINT_STATES, body_topic("object"), DIAGNOSTICS, CMD_VEL):
        assert topics.get(topic, 0) > 0, (topic, topics)


WATCHDOG_HZ = RobotCalibration.watchdog_hz  #: the shipped calibration's RTDE watchdog


@pytest.mark.parametrize("when,sig", [
    pytest.param(w, g, marks=() if (w, g) == ("push", "KILL") else pytest.mark.slow,
                 id=f"{w}-SIG{g}") for w in ("push", "settle") for g in ("KILL", "TERM")])
def test_bringup_ur5_driver_killed_mid_run(tmp_path, files, cell, physics, when, sig,
                                           record_property) -> None:
    """The crash matrix's driver cases (the rest are in test_crash_matrix.py): bringup
    --robot ur5 against the fakes, the driver killed mid-push or while the objects settle.
    SIGKILL: the armed RTDE watchdog stops the robot; SIGTERM: the driver stops it
    itself. Either way bringup exits 3 naming the driver, and the MCAP decodes."""
    ur, _, _ = cell
    mcap = tmp_path / "run.mcap"
    shipped = {**CALIBRATION, "robot": {"watchdog_hz": WATCHDOG_HZ}}  # the shipped 10 Hz
    files["calibration"].write_text(yaml.safe_dump(shipped))
    proc = subprocess.Popen(BRINGUP + [
        "--robot", "ur5", "--robot-ip", HOST, "--mocap-server", HOST,
        "--calibration", str(files["calibration"]), "--scene", str(files["scene"]),
        "--scenario", "push-low", "--planner", "tampc", "--domain", bringup_domain(30),
        "--record", str(mcap), "--timeout", "50"], env=ros_env(30),
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    samples: list[tuple[float, float]] = []

    def speed() -> float:
        samples.append((time.monotonic(), float(np.linalg.norm(ur.tool_velocity()[:2]))))
        return samples[-1][1]

    try:
        pid = child_pid(proc.pid, "driver")
        wait_phase(speed, when)
        t_kill = time.monotonic()
        os.kill(pid, SIGNALS[sig])
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            speed()
            time.sleep(0.002)
        out, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    t_still = still_from(samples, t_kill)
    stop = None if t_still is None else t_still - t_kill
    counts, truncated = decode(mcap)
    record_property("crash_exit", proc.returncode)
    record_property("crash_stop_s", None if stop is None else round(stop, 3))
    record_property("crash_mcap", f"{sum(counts.values())} messages" + (", truncated" * truncated))
    print(f"driver SIG{sig} at {when}: exit {proc.returncode}, tool still after "
          f"{stop if stop is None else round(1000 * stop)} ms, MCAP {sum(counts.values())}")
    assert proc.returncode == 3 and "tamp-ur5-driver died" in out, out
    # SIGKILL: the RTDE watchdog (0.1 s) then the braking; SIGTERM: the driver's speedStop
    assert stop is not None and stop < 0.2, samples[-20:]
    assert counts[TOOL_POSE] > 0 and counts[CMD_VEL] > 0 and not truncated, counts


def mcap_counts(path: Path) -> dict[str, int]:
    """Messages per topic in an MCAP file."""
    return dict(decode(path)[0])
