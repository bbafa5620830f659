"""A recording misses nothing: every topic of a run, from its first message.

Ten short bringup episodes (push-low, mostly one action), two at a time (six bringups of
one episode and a batch of four), each checked from its MCAP alone; and the check itself
catches a recording with a hole in it.
"""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import pytest
from mcap.reader import make_reader
from mcap.writer import Writer
from rclpy.serialization import serialize_message
from rclpy.time import Time

from rostools import bringup_domain, ros_env
from tamp_bringup.recording_check import (
    CMD_VEL,
    PLAN,
    STATUS,
    check_recording,
    cut_short,
    read_run_with_cuts,
)
from tamp_planner.ros.markers import status_msg

ROOT = Path(__file__).resolve().parents[2]

BRINGUP = [sys.executable, str(ROOT / "bringup_scripts" / "bringup.py")]
SEEDS = range(10)  #: tuning seeds: nothing here is reported as a result
DOMAINS = range(73, 83)


def _bringup(tmp_path: Path, seed: int, domain: int, episodes: int = 1,
             extra: tuple[str, ...] = ()) -> list[tuple[dict, Path]]:
    """One bringup of push-low from seed: [(record, mcap)] for each of its episodes."""
    mcap = tmp_path / f"push-low-{seed}.mcap"
    done = subprocess.run(BRINGUP + ["--scenario", "push-low", "--seed", str(seed), "--record",
                                     str(mcap), "--domain", bringup_domain(domain), "--json",
                                     "--episodes", str(episodes), *extra],
                          capture_output=True, text=True, timeout=180 * episodes,
                          env=ros_env(domain))
    # 0 success, 1 the task failed (a drop, now and then): either way a whole recording
    assert done.returncode in (0, 1), done.stdout + done.stderr
    records = [json.loads(line) for line in done.stdout.splitlines() if line.startswith("{")]
    assert [r["seed"] for r in records] == list(range(seed, seed + episodes)), done.stdout
    return [(r, Path(r["mcap"])) for r in records]


@pytest.mark.slow  # about 105 s on 2 cores; `make test` keeps the recorded full episode
def test_ten_short_episodes_are_recorded_whole(tmp_path: Path) -> None:
    # six bringups of one episode, two at a time, beside them one batch of four (the sim
    # bridge stays up and loads each next scene)
    jobs = [(seed, domain, 1) for seed, domain in zip(SEEDS[:6], DOMAINS, strict=False)]
    jobs.append((SEEDS[6], DOMAINS[6], 4))
    with ThreadPoolExecutor(2) as pool:
        runs = [run for runs in pool.map(lambda job: _bringup(tmp_path, *job), jobs)
                for run in runs]
    assert sorted(r["seed"] for r, _ in runs) == list(SEEDS)
    batch = [r for r, _ in runs if r["seed"] >= SEEDS[6]]
    assert len({r["processes"]["execution"]["pid"] for r in batch}) == 1  # one bridge
    for record, mcap in runs:
        assert record["recording"] == [], record  # bringup's own check of its recording
        assert record["scene"] == f"push-low-{record['seed']}", record
        states, plans, commands, cuts, truncated = read_run_with_cuts(mcap)
        final = "success" if record["success"] else "failed"
        assert not truncated and states[-1] == final, (mcap, states[-3:])
        assert len(plans) >= record["n_actions"] >= 1
        moving = sum(1 for _, m in commands if m)
        # 50 Hz for 0.5 s, but for an action the planner cut short and said so (on a loaded
        # machine the object's pose once went 0.2 s stale mid-push: "action aborted")
        cut = sum(cut_short(plans, cuts, record["n_actions"]))
        assert moving >= 0.8 * 25 * (record["n_actions"] - cut), (mcap, moving, cut)
        assert check_recording(mcap, record["n_actions"]) == []
        print(f"{mcap.name}: {record['n_actions']} actions ({cut} cut short), {len(plans)} "
              f"plans, {moving} moving commands, {len(commands)} commands, last status "
              f"{states[-1]}")


def _rewrite(src: Path, dst: Path,
             each: Callable[[Any, Any, Callable[[str, int, bytes, int], None]], None]) -> None:
    """dst: src passed message by message (log-time order) through each(channel, message,
    write), which writes what it keeps with write(topic, log_time, data, publish_time) on
    src's channels."""
    with src.open("rb") as f, dst.open("wb") as out:
        reader = make_reader(f)
        summary = reader.get_summary()
        writer = Writer(out)
        writer.start(profile="ros2")
        schemas = {sid: writer.register_schema(sc.name, sc.encoding, sc.data)
                   for sid, sc in summary.schemas.items()}
        channels = {c.topic: writer.register_channel(c.topic, c.message_encoding,
                                                     schemas[c.schema_id], dict(c.metadata))
                    for c in summary.channels.values()}

        def write(topic: str, log_time: int, data: bytes, publish_time: int) -> None:
            writer.add_message(channels[topic], log_time, data, publish_time)

        for _, channel, message in reader.iter_messages(log_time_order=True):
            each(channel, message, write)
        writer.finish()


def _copy_without(src: Path, dst: Path, topic: str, keep_first: int = 0,
                  cut_status: str | None = None) -> None:
    """dst: src with the messages of topic left out (after its first keep_first); with
    cut_status, a /tamp/status saying so (reason cut_status) just after every plan."""
    seen = [0]

    def each(channel: Any, message: Any, write: Callable) -> None:
        if channel.topic == topic:
            seen[0] += 1
            if seen[0] > keep_first:
                return
        write(channel.topic, message.log_time, message.data, message.publish_time)
        if cut_status and channel.topic == PLAN:
            # stamped as the planner would, just after its plan (rtf 1: wall time)
            data = serialize_message(status_msg(
                {"state": "running", "reason": cut_status},
                Time(nanoseconds=message.log_time + 1).to_msg()))
            write(STATUS, message.log_time + 1, data, message.log_time + 1)

    _rewrite(src, dst, each)


def _copy_logged_late(src: Path, dst: Path, topic: str, late_ns: int) -> None:
    """dst: src with the messages of topic logged late_ns later (a recorder that stalled
    on it and drained it after the other topics), their stamps as they were."""
    def each(channel: Any, message: Any, write: Callable) -> None:
        late = late_ns if channel.topic == topic else 0
        write(channel.topic, message.log_time + late, message.data, message.publish_time + late)

    _rewrite(src, dst, each)


def test_the_check_names_what_a_recording_misses(tmp_path: Path) -> None:
    # without noise: one short episode (with it, seed 3 once took 72 actions and 100 s)
    (record, mcap), = _bringup(tmp_path, 3, 83, extra=("--uncertainty", "none"))
    n = record["n_actions"]
    assert check_recording(mcap, n) == []
    cases = {CMD_VEL: f"{CMD_VEL} has", PLAN: f"{PLAN} holds 0", STATUS: f"no {STATUS}"}
    for topic, needle in cases.items():
        holey = tmp_path / f"without-{topic.strip('/').replace('/', '-')}.mcap"
        _copy_without(mcap, holey, topic)
        problems = check_recording(holey, n)
        assert any(needle in p for p in problems), (topic, problems)
    # an action the planner cut short, and said so, is its story, not a hole
    excused = tmp_path / "aborted.mcap"
    _copy_without(mcap, excused, CMD_VEL,
                  cut_status="action aborted: pose of tool is stale (0.21 s old)")
    assert check_recording(excused, n) == [], check_recording(excused, n)
    # the plans logged 2 s late (after their actions' commands): the commands still count
    # for their action, as the check goes by the planner's stamps, not by when the
    # recorder got round to a topic
    late = tmp_path / "late.mcap"
    _copy_logged_late(mcap, late, PLAN, 2_000_000_000)
    assert check_recording(late, n) == [], check_recording(late, n)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(mcap.read_bytes()[: mcap.stat().st_size // 2])
    assert check_recording(cut, n)  # half a file: truncated, the end missing
