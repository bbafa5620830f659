"""Behaviour tests for bringup_scripts/record.py, replay.py and mcap_profile.py.

Each test that talks ROS uses its own ROS_DOMAIN_ID (90-93) with localhost-only discovery;
every subprocess is killed by the ``procs`` fixture, whatever happens.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rostools import Starter, ros_domain, ros_env
from tamp_bringup import mcap_profile, replay

REPO = Path(__file__).resolve().parents[2]

RECORD = REPO / "bringup_scripts" / "record.py"
REPLAY = REPO / "bringup_scripts" / "replay.py"
PUB_DEMO = Path(__file__).resolve().parent / "helpers" / "pub_demo.py"
POSE = "/optitrack/box/pose"
STATUS = "/tamp/status"



def _py(script: Path, *args: object) -> list[str]:
    """Command line running a script with this interpreter."""
    return [sys.executable, str(script), *map(str, args)]


def wait_for_text(path: Path, text: str, timeout_s: float) -> None:
    """Wait until ``text`` appears in the file ``path``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if path.exists() and text in path.read_text(errors="replace"):
            return
        time.sleep(0.05)
    raise AssertionError(f"{text!r} not in {path} after {timeout_s} s")


def read_pub_log(path: Path) -> list[tuple[str, int, int]]:
    """Parse pub_demo's log: (topic, counter, send time ns) per message sent."""
    rows = []
    for line in path.read_text().splitlines():
        topic, counter, stamp = line.split()
        rows.append((topic, int(counter), int(stamp)))
    return rows


def start_recording(procs: Starter, tmp_path: Path, domain: int, duration_s: float) -> tuple[
        subprocess.Popen, subprocess.Popen, Path]:
    """Start the recorder and then pub_demo (which waits for the recorder's subscriptions)."""
    out = tmp_path / "run.mcap"
    recorder = procs(_py(RECORD, "--out", out, "--domain", ros_domain(domain)), domain,
                     "recorder")
    wait_for_text(tmp_path / "recorder.txt", "recording to", 20)
    publisher = procs(_py(PUB_DEMO, "--duration", duration_s, "--wait-subscribers", 1,
                          "--log", tmp_path / "pub.log"), domain, "pub")
    return recorder, publisher, out


def record_demo(procs: Starter, tmp_path: Path, domain: int, duration_s: float) -> Path:
    """Record a whole pub_demo run, stop the recorder with SIGINT; return the MCAP path."""
    recorder, publisher, out = start_recording(procs, tmp_path, domain, duration_s)
    assert publisher.wait(timeout=duration_s + 20) == 0
    recorder.send_signal(signal.SIGINT)
    assert recorder.wait(timeout=15) == 0
    return out


def counter_of(topic: str, msg: object) -> int:
    """The counter pub_demo put in a decoded message."""
    if topic == POSE:
        return int(msg.pose.position.x)
    return int(msg.status[0].values[0].value)


def is_subsequence(part: list[bytes], whole: list[bytes]) -> bool:
    """True if ``part`` appears in ``whole`` in the same order (gaps allowed)."""
    remaining = iter(whole)
    return all(item in remaining for item in part)


def test_record_sigint_writes_ros2_profile_mcap(procs: Starter, tmp_path: Path) -> None:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out = record_demo(procs, tmp_path, domain=90, duration_s=2.0)
    assert "recorded " in (tmp_path / "recorder.txt").read_text()
    with open(out, "rb") as handle:
        reader = make_reader(handle, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        assert summary is not None
        for channel in summary.channels.values():
            assert channel.message_encoding == "cdr"
            assert summary.schemas[channel.schema_id].encoding == "ros2msg"
            assert mcap_profile.parse_qos_yaml(channel.metadata["offered_qos_profiles"])
        qos = {c.topic: mcap_profile.qos_from_yaml(c.metadata["offered_qos_profiles"])
               for c in summary.channels.values()}
        counters: dict[str, list[int]] = {POSE: [], STATUS: []}
        for _, channel, _, decoded in reader.iter_decoded_messages():
            if channel.topic in counters:
                counters[channel.topic].append(counter_of(channel.topic, decoded))
    assert qos[POSE].reliability.short_key == "best_effort"
    assert qos[STATUS].reliability.short_key == "reliable"
    sent = read_pub_log(tmp_path / "pub.log")
    for topic, values in counters.items():
        assert values, f"nothing recorded on {topic}"
        assert values == sorted(set(values)), f"{topic} counters not strictly increasing"
    assert counters[STATUS] == [c for t, c, _ in sent if t == STATUS]  # reliable: all of them
    assert len(counters[POSE]) >= 0.8 * sum(1 for t, _, _ in sent if t == POSE)


def test_sigkill_loses_at_most_the_last_second(procs: Starter, tmp_path: Path) -> None:
    from geometry_msgs.msg import PoseStamped
    from rclpy.serialization import deserialize_message

    recorder, publisher, out = start_recording(procs, tmp_path, domain=91, duration_s=10.0)
    wait_for_text(tmp_path / "pub.log", POSE, 20)
    time.sleep(2.5)  # record ~2.5 s of data (not a discovery wait)
    kill_ns = time.time_ns()
    recorder.kill()
    recorder.wait(timeout=10)
    publisher.terminate()
    publisher.wait(timeout=10)

    messages = replay.read_messages(out)
    got = list(messages)
    assert messages.truncated
    assert got, "no message survived the kill"
    last_sent_ns = max(stamp for _, _, stamp in read_pub_log(tmp_path / "pub.log")
                       if stamp < kill_ns)
    last_logged_ns = max(m.log_time_ns for m in got)
    assert last_logged_ns <= kill_ns
    assert last_sent_ns - last_logged_ns < 1_000_000_000
    poses = [deserialize_message(m.data, PoseStamped) for m in got if m.topic == POSE]
    values = [int(p.pose.position.x) for p in poses]
    assert values == sorted(set(values))


def test_replay_reproduces_the_recording(procs: Starter, tmp_path: Path,
                                         monkeypatch: pytest.MonkeyPatch) -> None:
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseStamped
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    domain = 92
    out = record_demo(procs, tmp_path, domain=domain, duration_s=1.5)
    recorded = list(replay.read_messages(out, [POSE, STATUS]))
    expected = {t: [m.data for m in recorded if m.topic == t] for t in (POSE, STATUS)}
    recorded_span_s = (recorded[-1].log_time_ns - recorded[0].log_time_ns) / 1e9

    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    context = Context()
    rclpy.init(context=context, domain_id=ros_domain(domain))
    received: dict[str, list[bytes]] = {POSE: [], STATUS: []}
    arrival: list[float] = []
    try:
        node = Node("replay_check", context=context)
        for topic, msg_type, reliability in ((POSE, PoseStamped, ReliabilityPolicy.BEST_EFFORT),
                                              (STATUS, DiagnosticArray,
                                               ReliabilityPolicy.RELIABLE)):
            node.create_subscription(
                msg_type, topic,
                lambda data, t=topic: (received[t].append(data), arrival.append(time.monotonic())),
                QoSProfile(depth=1000, reliability=reliability), raw=True)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(node)
        player = procs(_py(REPLAY, out, "--topics", POSE, STATUS, "--wait-subscribers", 1),
                       domain, "replay")
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and (
                player.poll() is None or len(received[STATUS]) < len(expected[STATUS])):
            executor.spin_once(timeout_sec=0.05)
            if player.poll() is not None:
                deadline = min(deadline, time.monotonic() + 3)
        assert player.wait(timeout=10) == 0, (tmp_path / "replay.txt").read_text()
    finally:
        rclpy.try_shutdown(context=context)
    assert received[STATUS] == expected[STATUS]
    assert is_subsequence(received[POSE], expected[POSE])
    assert len(received[POSE]) >= 0.8 * len(expected[POSE])
    replay_span_s = arrival[-1] - arrival[0]
    assert 0.8 * recorded_span_s <= replay_span_s <= recorded_span_s + 1.5


def test_replay_missing_file_exits_2(tmp_path: Path) -> None:
    missing = tmp_path / "missing.mcap"
    result = subprocess.run([sys.executable, str(REPLAY), str(missing)], capture_output=True,
                            text=True, timeout=60, env=ros_env(93))
    assert result.returncode == 2
    assert result.stderr.strip().splitlines() == [f"replay.py: error: no such file: {missing}"]
    bad = subprocess.run([sys.executable, str(REPLAY), str(missing), "--rate", "-1"],
                         capture_output=True, text=True, timeout=60, env=ros_env(93))
    assert bad.returncode == 2
    assert len(bad.stderr.strip().splitlines()) == 1


def test_message_definition_matches_rosbag2_layout() -> None:
    text = mcap_profile.message_definition("geometry_msgs/msg/PoseStamped")
    own = (Path(sys.prefix) / "share/geometry_msgs/msg/PoseStamped.msg").read_text()
    assert text.startswith(own)
    headers = [line for line in text.splitlines() if line.startswith("MSG: ")]
    assert headers == ["MSG: geometry_msgs/Pose", "MSG: geometry_msgs/Point",
                       "MSG: geometry_msgs/Quaternion", "MSG: std_msgs/Header",
                       "MSG: builtin_interfaces/Time"]
    assert text.count("\n" + "=" * 80 + "\nMSG: ") == len(headers)


def test_qos_yaml_round_trip() -> None:
    from rclpy.duration import Infinite
    from rclpy.qos import DurabilityPolicy, qos_profile_sensor_data

    text = mcap_profile.qos_to_yaml([qos_profile_sensor_data])
    assert text.splitlines()[:4] == ["- history: keep_last", "  depth: 5",
                                     "  reliability: best_effort", "  durability: volatile"]
    back = mcap_profile.qos_from_yaml(text)
    assert (back.depth, back.reliability, back.durability) == (
        5, qos_profile_sensor_data.reliability, DurabilityPolicy.VOLATILE)
    legacy = mcap_profile.qos_to_yaml([qos_profile_sensor_data], int_enums=True)
    assert "  reliability: 2" in legacy.splitlines()
    assert mcap_profile.qos_from_yaml(legacy).reliability == qos_profile_sensor_data.reliability
    infinite = text.replace("sec: 0\n    nsec: 0", "sec: 9223372036\n    nsec: 854775807")
    assert mcap_profile.qos_from_yaml(infinite).deadline == Infinite
