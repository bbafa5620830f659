"""`bringup --check`: the preflight. Connect to everything a run needs and move nothing; one
line per check (ok, or FAILED with the reason and what to do), then a summary line; with
--json the record as the last line. Exit status 0 when every check passes, 3 when any fails
(2 stays bad arguments).

--robot ur5: the scene (and --params-file, as a run checks it), the calibration, the ROS
domain bringup would take (its lock, rclpy on it, none of the stack's topics published
there yet: discovery gets DISCOVERY_S), and the cell (`tamp_ur5_driver.preflight`: UR
controller, control program, RTDE rate, gripper, motion capture, each rigid body the run
needs).
--robot sim: the scene (and --params-file), the ROS domain, then the sim bridge of the
scene on that domain (started and stopped again) and each of its streams (tool pose, joint
states, every object's pose) at its rate. Nothing publishes a command: nothing moves.

Each measurement lasts --check-seconds (default 3 s); the probes run side by side.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import asdict
from pathlib import Path

from tamp_ur5_driver.preflight import RATE_TOLERANCE, Check, failed, passed

from .processes import DomainLock, exit_words, node_commands, node_env, stop_process
from .supervisor import Spinner

DISCOVERY_S = 5.0  #: the graph is read this long after the probe starts: discovery on one
#: machine takes 0.1-0.3 s, now and then 2-3 s (measured here), and over 3 s once under load
#: (a CI run): Fast DDS announces a participant 5 times at 0.1 s, then every 3 s, so a lost
#: first round costs a period; a publisher seen ends it
SETTLE_S = 0.3  #: after the first foreign publisher, how long the others may take to show
START_TIMEOUT_S = 30.0  #: the sim bridge's first message of every stream, at most (s)
WARMUP_S = 0.5  #: the bridge's first half second of streaming is not measured (s)
_FASTEST = re.compile(r"(\d+) commands clamped, (\d+) ignored, fastest applied ([\d.]+) m/s "
                      r"([\d.]+) rad/s")


class GraphProbe:
    """An rclpy node on a domain: who publishes the stack's topics, and what arrives on the
    topics it listens to. It publishes nothing."""

    def __init__(self, domain: int) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.node import Node
        from rclpy.signals import SignalHandlerOptions

        self._rclpy, self.context = rclpy, Context()
        rclpy.init(context=self.context, domain_id=domain,
                   signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node("tamp_preflight", context=self.context, enable_rosout=False)
        self.started = time.monotonic()
        self.lock = threading.Lock()
        self.heard: dict[str, list[tuple[float, float]]] = {}  #: topic -> (arrival, stamp s)
        self._spinner = Spinner(rclpy, self.node, self.context)

    def publishers(self, topics: list[str]) -> dict[str, int]:
        """Publishers of each topic on the domain: once discovery had DISCOVERY_S since the
        probe started, or SETTLE_S after the first one showed."""
        end = self.started + DISCOVERY_S
        while True:
            counts = {t: self.node.count_publishers(t) for t in topics}
            if any(counts.values()):
                end = min(end, time.monotonic() + SETTLE_S)
            if time.monotonic() >= end:
                return counts
            time.sleep(0.05)

    def others(self) -> list[str]:
        """The other nodes on the domain."""
        return sorted({n for n, _ in self.node.get_node_names_and_namespaces()}
                      - {self.node.get_name()})

    def listen(self, topic: str, msg_type: type) -> None:
        """Record (arrival monotonic s, header stamp s) of every message on topic."""
        from tamp_planner.ros.interface import SENSOR_QOS

        self.heard[topic] = []

        def record(msg) -> None:
            stamp = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
            with self.lock:
                self.heard[topic].append((time.monotonic(), stamp))

        self.node.create_subscription(msg_type, topic, record, SENSOR_QOS)

    def messages(self, topic: str) -> list[tuple[float, float]]:
        """What arrived on a topic listened to."""
        with self.lock:
            return list(self.heard[topic])

    def close(self) -> None:
        """Stop spinning and shut the context down."""
        self._spinner.close()


# --- scene and domain ---------------------------------------------------------------------
def scene_check(args: argparse.Namespace, tmp: Path) -> tuple[Check, Path | None, list[str]]:
    """The scene valid (--scene, or the generated one written as the nodes would read it);
    with its file and its objects' names."""
    from tamp_planner.scenarios import make_scene
    from tamp_planner.scene import load_scene

    try:
        if args.scene:
            path, what = Path(args.scene).resolve(), args.scene
        else:
            path, what = tmp / "scene.yaml", f"{args.scenario} seed {args.seed} (generated)"
            path.write_text(make_scene(args.scenario, args.seed).to_yaml())
        scene = load_scene(path)
    except (ValueError, OSError) as exc:
        return failed("scene", f"{args.scene or args.scenario}: {exc}", "give --scene a "
                      "valid scene file, or a known --scenario"), None, []
    bodies = [o.name for o in scene.objects]
    return passed("scene", f"{what}: {len(bodies)} object(s): {', '.join(bodies)}"), path, bodies


def params_check(args: argparse.Namespace, scene_file: Path | None) -> list[Check]:
    """--params-file (if given) as a run checks it: every node's parameters valid."""
    from .params_file import check_params_file

    if getattr(args, "params_file", None) is None:
        return []
    name = "parameter file"
    if scene_file is None:
        return [failed(name, "not checked: no valid scene", "see scene")]
    try:
        warnings = check_params_file(args, scene_file)
    except (ValueError, OSError) as exc:
        return [failed(name, str(exc), "fix the file (docs/ros.md: parameter files)")]
    return [passed(name, f"{args.params_file}: every node's parameters valid"
                   + "".join(f"; warning: {w}" for w in warnings))]


def pose_rate_hz(args: argparse.Namespace) -> float:
    """The sim bridge's pose_rate_hz as it will get it: its default, or --params-file's."""
    from tamp_planner.ros.params_example import scheme_of
    from tamp_planner.ros.params_file import read_params_file
    from tamp_sim_bridge.params import BridgeParams

    rate = BridgeParams.__dataclass_fields__["pose_rate_hz"].default
    if getattr(args, "params_file", None) is not None:
        node = scheme_of("tamp-sim-bridge").node_name
        rate = read_params_file(args.params_file).values_for(node).get("pose_rate_hz", rate)
    return float(rate)


def open_domain(args: argparse.Namespace) -> tuple[Check | None, DomainLock | None,
                                                   GraphProbe | None]:
    """The domain bringup would take (its lock) and a probe on it, in the environment of
    bringup's nodes (localhost discovery); or the failed check."""
    try:
        lock = DomainLock(args.domain)
    except (RuntimeError, OSError) as exc:
        return failed("ROS domain", str(exc), "give --domain a free id, or leave --domain out "
                      "(bringup takes a free one)"), None, None
    os.environ.update(node_env(lock.domain))
    try:
        return None, lock, GraphProbe(lock.domain)
    except Exception as exc:  # rcl's errors are RuntimeErrors, others may come
        lock.release()
        return failed("ROS domain", f"rclpy does not initialize on domain {lock.domain}: "
                      f"{exc}", "check the ROS 2 environment (`make env`, AMENT_PREFIX_PATH)"
                      ), None, None


def graph_check(domain: int, probe: GraphProbe, bodies: list[str]) -> Check:
    """None of the stack's topics has a publisher on the domain yet."""
    from tamp_planner.ros.interface import stack_topics

    topics = [t.name for t in stack_topics(bodies)]
    busy = {t: n for t, n in probe.publishers(topics).items() if n}
    others = probe.others()
    nodes = f"; nodes there: {', '.join(others)}" if others else ""
    values = {"domain": domain, "published": busy, "nodes": others}
    if busy:
        listed = ", ".join(f"{t} ({n})" for t, n in busy.items())
        return failed("ROS domain", f"domain {domain}: the stack's topics already have "
                      f"publishers: {listed}{nodes}", "another stack runs on this domain: "
                      "stop it, or give --domain a free id", **values)
    return passed("ROS domain", f"domain {domain} (localhost discovery): rclpy initializes on "
                  f"it, none of the stack's {len(topics)} topics has a publisher{nodes}",
                  **values)


# --- the sim bridge -----------------------------------------------------------------------
def streams_of(bodies: list[str]) -> dict[str, type]:
    """The sim bridge's streams: topic -> message type."""
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import JointState

    from tamp_planner.ros.interface import JOINT_STATES, TOOL_POSE, body_topic

    return {TOOL_POSE: PoseStamped, JOINT_STATES: JointState,
            **{body_topic(b): PoseStamped for b in bodies}}


def wait_streams(probe: GraphProbe, topics: list[str], proc: subprocess.Popen,
                 timeout_s: float) -> float | None:
    """Seconds until every topic had a message; None if the bridge died or time ran out."""
    start = time.monotonic()
    while time.monotonic() - start < timeout_s and proc.poll() is None:
        if all(probe.messages(t) for t in topics):
            return time.monotonic() - start
        time.sleep(0.02)
    return None


def bridge_check(proc: subprocess.Popen, log: Path, started_s: float | None,
                 command: list[str]) -> Check:
    """The bridge started, streamed, stopped cleanly, and applied no command."""
    text = log.read_text(errors="replace")
    last = (text.strip().splitlines() or ["(no output)"])[-1]
    found = _FASTEST.search(text)
    values: dict[str, object] = {"start_s": None if started_s is None else round(started_s, 2),
                                 "exit": proc.returncode}
    if found:
        values.update(clamped=int(found[1]), ignored=int(found[2]),
                      fastest_m_s=float(found[3]), fastest_rad_s=float(found[4]))
    run_alone = f"run it alone to see why: {' '.join(command)}"
    if started_s is None:
        why = "did not stream within " \
              f"{START_TIMEOUT_S:g} s" if proc.returncode in (0, None) else "died"
        return failed("sim bridge", f"tamp-sim-bridge {why} ({exit_words(proc.returncode)}): "
                      f"{last}", run_alone, **values)
    if proc.returncode != 0:
        return failed("sim bridge", f"tamp-sim-bridge ended with {exit_words(proc.returncode)}:"
                      f" {last}", run_alone, **values)
    moved = f"; {found[0]}" if found else ""
    if found and (float(found[3]) > 0 or float(found[4]) > 0):
        return failed("sim bridge", f"a command reached the bridge during the check{moved}",
                      "something else publishes /tamp/cmd_vel on the domain: stop it",
                      **values)
    return passed("sim bridge", f"started, every stream within {started_s:.1f} s, stopped "
                  f"again{moved}", **values)


def stream_check(topic: str, heard: list[tuple[float, float]], window: tuple[float, float],
                 expected_hz: float) -> Check:
    """A stream's rate over the window, by its stamps (messages over their span: the
    bridge publishes on its physics steps, so single gaps vary), against the expected one."""
    stamps = [s for a, s in heard if window[0] <= a <= window[1]]
    span = stamps[-1] - stamps[0] if len(stamps) > 1 else 0.0
    hz = (len(stamps) - 1) / span if span > 0 else None
    values = {"rate_hz": hz and round(hz, 1), "expected_hz": expected_hz,
              "messages": len(stamps), "window_s": round(window[1] - window[0], 2)}
    got = f"{len(stamps)} messages in {window[1] - window[0]:.1f} s"
    if hz is None or hz < RATE_TOLERANCE * expected_hz:
        return failed(f"stream {topic}", f"{hz or 0:.1f} Hz ({got}), expected "
                      f"{expected_hz:g} Hz", "the machine is too busy for the sim in real "
                      "time: stop other work and check again", **values)
    return passed(f"stream {topic}", f"{hz:.1f} Hz ({got}), expected {expected_hz:g} Hz",
                  **values)


def bridge_checks(args: argparse.Namespace, scene_file: Path, bodies: list[str], domain: int,
                  probe: GraphProbe, tmp: Path) -> list[Check]:
    """Start the sim bridge on the scene, measure its streams, stop it."""
    expected = pose_rate_hz(args)  # the stamps' rate, in sim time
    streams = streams_of(bodies)
    for topic, msg_type in streams.items():
        probe.listen(topic, msg_type)
    command = node_commands(args, scene_file)["tamp-sim-bridge"]
    log = tmp / "sim-bridge.log"
    with open(log, "wb") as out:
        proc = subprocess.Popen(command, env=node_env(domain), stdout=out,
                                stderr=subprocess.STDOUT)
    try:
        started = wait_streams(probe, list(streams), proc, START_TIMEOUT_S)
        t0 = time.monotonic() + WARMUP_S
        while started is not None and time.monotonic() - t0 < args.check_seconds \
                and proc.poll() is None:
            time.sleep(0.02)
        window = (t0, time.monotonic())
    finally:
        stop_process(proc)
    checks = [bridge_check(proc, log, started, command)]
    for topic in streams:
        if started is None:
            checks.append(failed(f"stream {topic}", "not measured (see sim bridge)",
                                 "clear the sim bridge's problem first"))
        else:
            checks.append(stream_check(topic, probe.messages(topic), window, expected))
    return checks


# --- the two checks -----------------------------------------------------------------------
def not_checked(names: list[str], why: str, fix: str) -> list[Check]:
    """Checks that could not run."""
    return [failed(n, f"not checked: {why}", fix) for n in names]


def check_sim(args: argparse.Namespace, tmp: Path) -> list[Check]:
    """Scene, domain, the sim bridge and its streams."""
    scene, scene_file, bodies = scene_check(args, tmp)
    first = [scene, *params_check(args, scene_file)]
    later = ["sim bridge", *(f"stream {t}" for t in streams_of(bodies))]
    problem, lock, probe = open_domain(args)
    if problem is not None:
        return [*first, problem, *not_checked(later, "no ROS domain", "see ROS domain")]
    try:
        graph = graph_check(lock.domain, probe, bodies)
        bad = [c.name for c in first if not c.ok]
        if bad:
            return [*first, graph, *not_checked(later, f"no valid {bad[0]}", f"see {bad[0]}")]
        if not graph.ok:
            return [*first, graph, *not_checked(later, "the domain is not free",
                                                "see ROS domain")]
        return [*first, graph, *bridge_checks(args, scene_file, bodies, lock.domain, probe,
                                              tmp)]
    finally:
        probe.close()
        lock.release()


def check_ur5(args: argparse.Namespace, tmp: Path) -> list[Check]:
    """Scene, calibration, domain and the cell (its probes side by side with discovery)."""
    from tamp_ur5_driver.preflight import cell_checks

    scene, scene_file, bodies = scene_check(args, tmp)
    first = [scene, *params_check(args, scene_file)]
    problem, lock, probe = open_domain(args)
    try:
        cell = cell_checks(args.robot_ip, args.mocap_server, args.calibration, bodies,
                           args.check_seconds)
        graph = problem or graph_check(lock.domain, probe, bodies)
    finally:
        if probe is not None:
            probe.close()
        if lock is not None:
            lock.release()
    return [*first, cell[0], graph, *cell[1:]]


def line(c: Check) -> str:
    """One check's line."""
    if c.ok:
        return f"ok      {c.name}: {c.detail}"
    return f"FAILED  {c.name}: {c.detail}; to do: {c.fix}"


def run_check(args: argparse.Namespace) -> int:
    """bringup --check: print a line per check and the summary (and the JSON record); 0 when
    every check passes, 3 when any fails."""
    where = (f"UR controller {args.robot_ip}, Motive {args.mocap_server}, calibration "
             f"{args.calibration}" if args.robot == "ur5" else "the sim bridge")
    print(f"bringup --check ({args.robot}): {where}; {args.check_seconds:g} s measurements; "
          "nothing is moved", flush=True)
    start = time.monotonic()
    with tempfile.TemporaryDirectory(prefix="tamp-check-") as tmp:
        checks = (check_ur5 if args.robot == "ur5" else check_sim)(args, Path(tmp))
    for c in checks:
        print(line(c))
    bad = [c.name for c in checks if not c.ok]
    print(f"bringup --check: {len(checks) - len(bad)} of {len(checks)} checks ok" + (
        f"; FAILED: {', '.join(bad)}" if bad else ": ready to run"), flush=True)
    if args.json:
        print(json.dumps({"check": args.robot, "ok": not bad, "failed": bad,
                          "checks": [asdict(c) for c in checks],
                          "window_s": args.check_seconds,
                          "wall_time_s": round(time.monotonic() - start, 2)}))
    sys.stdout.flush()
    return 3 if bad else 0
