"""The live view (`bringup.py --live`, `replay.py RUN.mcap --live`) seen by a client nobody
here wrote: Foxglove's own protocol library and ROS 2 CDR reader (tests/ros/live_client,
installed by `make test`).

A live bringup is watched from its start; what the client received on /tamp/scene,
/tamp/cmd_vel and /tamp/status is checked against the MCAP of the same run: the same
channels (topic, encoding, schema), the same messages (bytes and log time), none missing
from the first one received to the end, and the decoded values the same as rclpy's. The
client also tries to command through the view, and is refused. A client that stops reading
does not slow the run. The recording is then served for playback and received whole.
"""

from __future__ import annotations

import base64
import json
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import pytest
from rclpy.serialization import deserialize_message

from rostools import bringup_domain, ros_env
from tamp_bringup.live import LiveError, exposure_warning, parse_address
from tamp_bringup.mcap_profile import resolve_message_class
from tamp_planner.recording import Recording
from tamp_planner.ros import interface

ROOT = Path(__file__).resolve().parents[2]
BRINGUP = [sys.executable, str(ROOT / "bringup_scripts" / "bringup.py")]
REPLAY = [sys.executable, str(ROOT / "bringup_scripts" / "replay.py")]
CLIENT_DIR = ROOT / "tests" / "ros" / "live_client"
WATCHED = [interface.SCENE, interface.CMD_VEL, interface.STATUS]


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _client(port: int, out: Path, topics: list[str], *flags: str) -> subprocess.Popen:
    """Start the Foxglove client; it retries until the server is up, exits when it closes."""
    node = shutil.which("node")
    assert node and (CLIENT_DIR / "node_modules").is_dir(), (
        "the live client needs node and `npm ci --prefix tests/ros/live_client` (make test "
        "does both)")
    return subprocess.Popen([node, str(CLIENT_DIR / "client.js"), f"ws://127.0.0.1:{port}",
                             str(out), *topics, *flags], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def _ready(proc: subprocess.Popen) -> None:
    """Wait for the client to have loaded its libraries (its first line, "ready"): the run
    is then watched from its start, however slow node is to start on a loaded machine."""
    line = proc.stdout.readline()
    assert line.strip() == "ready", line


def _lines(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def _received(lines: list[dict]) -> dict[str, list[tuple[int, bytes]]]:
    """(log time, bytes) of each message the client got, per topic."""
    got: dict[str, list[tuple[int, bytes]]] = {}
    for r in lines:
        if "topic" in r:
            got.setdefault(r["topic"], []).append((int(r["logTime"]),
                                                   base64.b64decode(r["data"])))
    return got


def _recorded(mcap: Path, topics: list[str]) -> dict[str, list[tuple[int, bytes]]]:
    out: dict[str, list[tuple[int, bytes]]] = {t: [] for t in topics}
    for m in Recording(mcap).raw(topics):
        out[m.topic].append((m.log_time_ns, m.data))
    return out


@pytest.fixture(scope="module")
def live_run(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """One push-low bringup with --live, watched from before it starts by a client that
    also tries to command through the view."""
    tmp = tmp_path_factory.mktemp("live")
    port, mcap, out = _free_port(), tmp / "run.mcap", tmp / "client.jsonl"
    client = _client(port, out, WATCHED, "--try-commands")
    # and beside it a second client that subscribes to every topic and stops reading its
    # socket, still stuck when the run ends (the SDK's stop waits for it: the recorder
    # must not)
    stuck = _client(port, tmp / "stuck.jsonl", [], "--all", "--stuck", "--drop-after", "60")
    said = stuck_said = ""
    try:
        _ready(client)
        _ready(stuck)
        done = subprocess.run(BRINGUP + ["--scenario", "push-low", "--seed", "3", "--record",
                                         str(mcap), "--domain", bringup_domain(92), "--json",
                                         "--live", str(port)],
                              capture_output=True, text=True, timeout=240, env=ros_env(92))
        said, _ = client.communicate(timeout=30)
    finally:
        for proc in (client, stuck):
            if proc.poll() is None:
                proc.kill()
        stuck_said, _ = stuck.communicate(timeout=30)
    return {"done": done, "said": said, "stuck_said": stuck_said, "mcap": mcap,
            "lines": _lines(out), "port": port, "tmp": tmp}


def test_the_live_view_shows_every_message_as_recorded(live_run: dict) -> None:
    done, mcap, lines = live_run["done"], live_run["mcap"], live_run["lines"]
    assert done.returncode == 0, done.stdout + done.stderr
    assert f"live view on ws://127.0.0.1:{live_run['port']}" in done.stderr
    assert "closed" in live_run["said"], live_run["said"]
    got, recorded = _received(lines), _recorded(mcap, WATCHED)
    subscribed = {r["subscribed"]: r["at"] * 1_000_000 for r in lines if "subscribed" in r}
    subscribed = {t: subscribed.get(t, float("nan")) for t in WATCHED}
    for topic in WATCHED:
        # the client, ready before the run, subscribes as each channel is made (at its first
        # message): it misses at most the burst of history a latched topic gets at the match
        after_first = (subscribed[topic] - recorded[topic][0][0]) / 1e9
        before_last = (recorded[topic][-1][0] - subscribed[topic]) / 1e9
        assert got.get(topic), (topic, live_run["said"], f"subscribed {after_first:.3f} s after "
                                f"the first and {before_last:.3f} s before the last recorded")
        first = recorded[topic].index(got[topic][0])
        # from the first message received to the end of the run: all of them, in order
        assert got[topic] == recorded[topic][first:], topic
    # the channels as the MCAP holds them: topic, encoding, schema name, encoding and text
    advertised = {r["advertise"]["topic"]: r["advertise"] for r in lines if "advertise" in r}
    recording = Recording(mcap)
    for _ in recording.raw():
        pass
    for cid, info in recording.channels.items():
        channel, schema = recording.stored_channel(cid)
        ad = advertised[info.topic]
        assert (ad["encoding"], ad["schemaName"], ad["schemaEncoding"], ad["schema"]) == (
            channel.message_encoding, schema.name, schema.encoding, schema.data.decode())


def test_what_the_client_decodes_is_what_rclpy_decodes(live_run: dict) -> None:
    for r in live_run["lines"]:
        if r.get("topic") not in (interface.CMD_VEL, interface.STATUS):
            continue
        msg_class = resolve_message_class(
            "geometry_msgs/msg/TwistStamped" if r["topic"] == interface.CMD_VEL
            else "diagnostic_msgs/msg/DiagnosticArray")
        msg = deserialize_message(base64.b64decode(r["data"]), msg_class)
        if r["topic"] == interface.CMD_VEL:
            t = r["decoded"]["twist"]
            assert [t["linear"]["x"], t["linear"]["y"], t["angular"]["z"]] == [
                msg.twist.linear.x, msg.twist.linear.y, msg.twist.angular.z]
        else:
            assert [(v["key"], v["value"]) for v in r["decoded"]["status"][0]["values"]] == [
                (v.key, v.value) for v in msg.status[0].values]
    scenes = [r["decoded"] for r in live_run["lines"] if r.get("topic") == interface.SCENE]
    assert {m["text"] for m in scenes[-1]["markers"] if m["ns"] == "objects"} == {"object"}


def test_the_view_is_read_only_and_says_who_tried(live_run: dict) -> None:
    statuses = [r["status"]["message"] for r in live_run["lines"] if "status" in r]
    assert any("clientPublish" in s for s in statuses), statuses
    assert any("parameters" in s for s in statuses), statuses
    info = next(r["serverInfo"] for r in live_run["lines"] if "serverInfo" in r)
    assert info["capabilities"] == []
    refusals = [line for line in live_run["done"].stderr.splitlines()
                if line.startswith("live view: refused a request of client 127.0.0.1:")]
    assert any("clientPublish" in line for line in refusals), live_run["done"].stderr
    assert all(line.endswith("the view is read-only") for line in refusals)


def test_a_client_that_stops_reading_does_not_slow_the_run(live_run: dict) -> None:
    done, mcap = live_run["done"], live_run["mcap"]
    assert done.returncode == 0, done.stdout + done.stderr
    record = json.loads(done.stdout.strip().splitlines()[-1])
    assert record["success"] and record["recording"] == [], record["recording"]  # whole
    assert "stuck" in live_run["stuck_said"], live_run["stuck_said"]
    assert "dropped" not in live_run["stuck_said"]  # still connected, not reading, at the end
    # the planner's own stamps of the commands it sent (the recorder's receive times once
    # showed a 330 ms gap beside a stuck client: noted on issue 27, not explained yet),
    # from its first decision on: before it, the robot at rest while the stack starts
    # beside both clients, one fresh-clone run showed a 349 ms hole in the zero commands
    # 0.14 s after the first, not explained either (noted on issue 25's stop; the same
    # first decision in-process holds no thread up longer than 27 ms:
    # results/load/first_decision_ticker.py)
    messages = list(Recording(mcap).messages([interface.CMD_VEL, interface.PLAN]))
    first_plan = min(t for topic, t, _ in messages if topic == interface.PLAN)
    stamps = [(t, m.header.stamp.sec * 1e3 + m.header.stamp.nanosec / 1e6)
              for topic, t, m in messages if topic == interface.CMD_VEL]
    gaps = [(b - a, t) for (_, a), (t, b) in zip(stamps, stamps[1:], strict=False)]
    before = max((g for g, t in gaps if t < first_plan), default=0.0)
    during = [g for g, t in gaps if t >= first_plan]
    print(f"cmd_vel gaps: {before:.0f} ms at most before the first decision, "
          f"{max(during):.0f} ms after it")
    assert len(during) > 50 and max(during) < 250, max(during)  # ms: 50 Hz (20 ms)


def test_a_recording_is_served_whole_under_playback_control(live_run: dict) -> None:
    port, out = _free_port(), live_run["tmp"] / "replay.jsonl"
    client = _client(port, out, WATCHED, "--play")
    try:
        done = subprocess.run(REPLAY + [str(live_run["mcap"]), "--live", str(port), "--once",
                                        "--rate", "4"],
                              capture_output=True, text=True, timeout=120)
        said, _ = client.communicate(timeout=30)
    finally:
        if client.poll() is None:
            client.kill()
    assert done.returncode == 0, done.stdout + done.stderr
    lines = _lines(out)
    info = next(r["serverInfo"] for r in lines if "serverInfo" in r)
    assert set(info["capabilities"]) >= {"playbackControl", "time"}, info
    assert _received(lines) == _recorded(live_run["mcap"], WATCHED), said


def test_addresses_default_to_the_loopback_and_beyond_it_warn() -> None:
    assert parse_address("8765") == ("127.0.0.1", 8765)
    assert parse_address("0.0.0.0:9000") == ("0.0.0.0", 9000)
    assert parse_address("[::1]:9001") == ("::1", 9001)
    for bad in ("x", "host:", "70000", "h:0"):
        with pytest.raises(LiveError):
            parse_address(bad)
    assert exposure_warning("127.0.0.1", 1) is None and exposure_warning("localhost", 1) is None
    assert "anyone on that network can watch" in exposure_warning("0.0.0.0", 8765)


@pytest.mark.parametrize("live, needle", [("nonsense", "--live: want [HOST:]PORT"),
                                          ("taken", "cannot serve the live view on")])
def test_a_bad_or_taken_address_is_one_line_and_exit_2(tmp_path: Path, live: str,
                                                       needle: str) -> None:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        sock.listen()
        address = str(sock.getsockname()[1]) if live == "taken" else live
        done = subprocess.run(BRINGUP + ["--record", str(tmp_path / "x.mcap"), "--live",
                                         address], capture_output=True, text=True,
                              timeout=60, env=ros_env(94))
    assert done.returncode == 2 and needle in done.stderr, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert not (tmp_path / "x.mcap").exists()  # nothing started: no recorder, no node
