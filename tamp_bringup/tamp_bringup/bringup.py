"""Bring up the stack: recorder, execution side (sim bridge or UR5 driver) and planner node.

    python bringup_scripts/bringup.py --robot sim --scenario push-high --seed 1 [--json]

Each node runs as its own process on a ROS domain id of its own (a lock file per id keeps
concurrent runs on one machine apart) with discovery kept on localhost. The script
supervises them: it ends when /tamp/status reports success or failure, and stops early,
gripper first, if a node dies or on Ctrl-C. Every run is recorded to MCAP (default
runs/<timestamp>.mcap), from the run's first message: the recorder subscribes up front to
the stack's topics, the planner starts once the recorder has recorded the execution node's
streams, and the planner acts only once the recorder matches its publishers. Before it
reports, bringup reads the recording back (`recording_check`). Exit status: 0 success,
1 task failed, 2 bad arguments, 3 a node (or the recorder) died or the run was
interrupted, 4 the episode ended but its recording misses part of it (what is said).

A batch (`--episodes N`) keeps the execution node up and runs a fresh recorder and planner
per episode: seeds seed .. seed+N-1, one MCAP and one summary (and JSON line) each, with
the memory, threads and open files of the long-lived processes after each episode. The
sim bridge loads the next scene through its parameters; at the real cell the operator
resets it and presses Enter. The exit status is the worst episode's; an abort (3) ends
the batch.
"""

from __future__ import annotations

import argparse
import fcntl
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import Any

from tamp_planner.cliargs import OneLineParser

from .record import ERROR, HEARD, STOPPING, spawn_recorder, stop_recorder
from .record import NODE_NAME as RECORDER_NODE
from .recording_check import check_recording

DOMAIN_IDS = range(1, 102)  #: ids a run may take (ROS 2 allows 0-101 on Linux)
#: how long (s) the planner waits for the recorder to hear the execution node (discovery
#: takes 0.1 s, now and then 2.5 s)
RECORD_WAIT_S = 15.0
PLANNERS = ("tampc", "uampc", "mpc")


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """The command line."""
    p = OneLineParser(tool="bringup",
                      description="Run one pushing episode over ROS 2, recorded to MCAP.")
    p.add_argument("--robot", choices=("sim", "ur5"), default="sim")
    p.add_argument("--scenario", "--task", dest="scenario", default="push-high",
                   help="scene generator (default push-high; --task: its old name)")
    p.add_argument("--seed", type=int, default=0, help="scene seed, and the nodes' seeds")
    p.add_argument("--scene", metavar="FILE", help="YAML scene instead of the generated one")
    p.add_argument("--planner", choices=PLANNERS, default="tampc")
    p.add_argument("--uncertainty", default="medium",
                   help="noise level of the planner's evaluation and of the simulation")
    p.add_argument("--record", metavar="PATH", help="MCAP file (default runs/<timestamp>.mcap)")
    p.add_argument("--domain", type=int, help="ROS domain id (default: a free one)")
    p.add_argument("--real-time-factor", type=float, default=1.0,
                   help="sim only: run physics this many times faster (publishes /clock)")
    p.add_argument("--timeout", type=float, default=240.0,
                   help="wall-clock seconds before the run is abandoned (default 240)")
    p.add_argument("--robot-ip", help="ur5: the robot controller's address")
    p.add_argument("--mocap-server", help="ur5: the Motive/NatNet server's address")
    p.add_argument("--calibration", help="ur5: calibration YAML")
    p.add_argument("--reality", default="exact", metavar="NAME|FILE",
                   help="sim only: how the simulated cell differs from the planner's model "
                        "(exact, mild, lab or a YAML file); the planner is not told")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="a planner setting of tamp_planner.config (dt=0.5, physics.timestep="
                        "0.01, ...) for the planner node; physics.* reach the sim bridge too")
    p.add_argument("--episodes", type=int, default=1, metavar="N",
                   help="run N episodes, seeds seed..seed+N-1, one MCAP each, in one bringup "
                        "(the sim bridge resets between them; at the real cell the operator "
                        "confirms each reset on stdin)")
    p.add_argument("--json", action="store_true",
                   help="print the run's record (EpisodeResult + mcap, robot, wall_time_s) "
                        "as the last line")
    args = p.parse_args(argv)
    from tamp_planner.config import parse_uncertainty
    from tamp_planner.reality import RealityError, load_reality

    try:
        parse_uncertainty(args.uncertainty)
    except ValueError as exc:
        p.error(f"--uncertainty: {exc}")
    try:
        load_reality(args.reality)
    except RealityError as exc:
        p.error(f"--reality: {exc}")
    if args.robot == "ur5" and args.reality != "exact":
        p.error("--reality is for the simulated cell (the real cell is its own reality)")
    for item in args.param:
        name, eq, value = item.partition("=")
        if not eq or not name or not value:
            p.error(f"--param wants NAME=VALUE, got {item!r}")
    if args.domain is not None and args.domain not in DOMAIN_IDS:
        p.error(f"--domain must be in {DOMAIN_IDS.start}..{DOMAIN_IDS.stop - 1}")
    if args.robot == "ur5" and not (args.robot_ip and args.mocap_server and args.calibration):
        p.error("--robot ur5 needs --robot-ip, --mocap-server and --calibration")
    if not args.real_time_factor > 0 or args.real_time_factor == float("inf"):
        p.error("--real-time-factor must be a finite number > 0")
    if args.episodes < 1:
        p.error("--episodes must be >= 1")
    if not 0 < args.timeout < float("inf"):
        p.error("--timeout must be a finite number > 0")
    return args


class DomainLock:
    """Holds an exclusive lock file for a ROS domain id for the life of a run."""

    def __init__(self, wanted: int | None) -> None:
        self._file = None
        for domain in [wanted] if wanted is not None else DOMAIN_IDS:
            f = open(Path(tempfile.gettempdir()) / f"tamp-ros-domain-{domain}.lock", "w")
            try:
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                f.close()
                continue
            self._file, self.domain = f, domain
            return
        raise RuntimeError(f"ROS domain {wanted} is in use by another run" if wanted is not None
                           else "no free ROS domain id")

    def release(self) -> None:
        """Let another run take the domain."""
        if self._file is not None:
            self._file.close()
            self._file = None


def node_env(domain: int) -> dict[str, str]:
    """Environment of every child: our domain, localhost discovery, message definitions."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    env["PYTHONUNBUFFERED"] = "1"
    return env


def _executable(name: str) -> str:
    """A console script of this environment (next to the interpreter), or on PATH."""
    local = Path(sys.executable).with_name(name)
    found = str(local) if local.exists() else shutil.which(name)
    if found is None:
        raise FileNotFoundError(f"{name} is not installed (run `make env`)")
    return found


def sim_time(args: argparse.Namespace) -> bool:
    """Whether the run's nodes go by the sim bridge's /clock (sim, off real time)."""
    return args.robot == "sim" and args.real_time_factor != 1.0


def node_commands(args: argparse.Namespace, scene_file: Path) -> dict[str, list[str]]:
    """name -> command line of the execution node and the planner node."""
    settings = [("-p", item.replace("=", ":=", 1)) for item in args.param]
    physics = [pair for pair in settings if pair[1].startswith("physics.")]
    planner = [_executable("tamp-planner-node"), "--ros-args",
               "-p", f"scene_file:={scene_file}", "-p", f"planner:={args.planner}",
               "-p", f"uncertainty:={args.uncertainty}", "-p", f"seed:={args.seed}",
               "-p", f"use_sim_time:={str(sim_time(args)).lower()}",
               "-p", f"await_recorder:={RECORDER_NODE}",
               *(word for pair in settings for word in pair)]
    if args.robot == "sim":  # the same seed: its execution streams (tamp_planner.streams)
        execution = [_executable("tamp-sim-bridge"), "--ros-args",
                     "-p", f"scene_file:={scene_file}", "-p", f"seed:={args.seed}",
                     "-p", f"uncertainty:={args.uncertainty}",
                     "-p", f"real_time_factor:={args.real_time_factor}",
                     "-p", f"reality:={args.reality}",
                     *(word for pair in physics for word in pair)]
        return {"tamp-sim-bridge": execution, "tamp-planner-node": planner}
    execution = [_executable("tamp-ur5-driver"), "--ros-args",
                 "-p", f"robot_ip:={args.robot_ip}", "-p", f"mocap_server:={args.mocap_server}",
                 "-p", f"scene_file:={scene_file}"]
    if args.calibration:
        execution += ["-p", f"calibration_file:={args.calibration}"]
    return {"tamp-ur5-driver": execution, "tamp-planner-node": planner}


@dataclass
class Watch:
    """What the bringup node has seen on /tamp/status."""

    state: str = "waiting"
    values: dict[str, str] = field(default_factory=dict)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def clear(self) -> None:
        """Forget the last episode's status."""
        with self.lock:
            self.state, self.values = "waiting", {}


class Supervisor:
    """A small rclpy node: watches /tamp/status and can stop the gripper itself. With
    sim_time its clock is the bridge's /clock, so that its commands are stamped on the
    clock the bridge checks them against."""

    def __init__(self, domain: int, sim_time: bool = False) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.parameter import Parameter
        from rclpy.signals import SignalHandlerOptions
        from std_msgs.msg import Float64

        from tamp_planner.ros import interface
        from tamp_planner.topics import status_values

        self._rclpy, self._ros_io, self.watch = rclpy, interface, Watch()
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain,
                   signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node("tamp_bringup", context=self.context, enable_rosout=False,
                         parameter_overrides=[Parameter("use_sim_time", value=sim_time)])
        self.cmd_pub = self.node.create_publisher(interface.TwistStamped, interface.CMD_VEL,
                                                  interface.COMMAND_QOS)
        self._float = Float64
        self.grip_pub = self.node.create_publisher(Float64, interface.GRIPPER_CMD,
                                                   interface.COMMAND_QOS)

        def on_status(msg: Any) -> None:
            values = status_values(msg)
            with self.watch.lock:
                self.watch.state = values.get("state", self.watch.state)
                self.watch.values = values

        self.node.create_subscription(DiagnosticArray, interface.STATUS, on_status,
                                      interface.RELIABLE_QOS)
        self._executor = SingleThreadedExecutor(context=self.context)
        self._executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        try:
            self._executor.spin()
        except Exception:  # context shut down
            pass

    def stop_gripper(self, seconds: float = 0.3) -> None:
        """Stream zero velocity for a moment (the execution node also stops on silence)."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            stamp = self.node.get_clock().now().to_msg()
            self.cmd_pub.publish(self._ros_io.twist_msg(0.0, 0.0, 0.0, stamp))
            self.grip_pub.publish(self._float(data=0.0))
            time.sleep(0.02)

    def reset_bridge(self, scene_file: str, seed: int, timeout_s: float = 15.0) -> str | None:
        """Set the sim bridge up for the next episode (its scene_file and seed parameters,
        through its parameter service); None, or why it did not take them."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        client = self.node.create_client(SetParameters, "/tamp_sim_bridge/set_parameters")
        try:
            if not client.wait_for_service(timeout_sec=timeout_s):
                return "the sim bridge's parameter service did not answer"
            request = SetParameters.Request(parameters=[
                Parameter("scene_file", value=scene_file).to_parameter_msg(),
                Parameter("seed", value=seed).to_parameter_msg()])
            future = client.call_async(request)
            deadline = time.monotonic() + timeout_s
            while not future.done():
                if time.monotonic() > deadline:
                    return f"the sim bridge did not reset within {timeout_s:.0f} s"
                time.sleep(0.01)
            refused = [r.reason for r in future.result().results if not r.successful]
            return f"the sim bridge refused the reset: {'; '.join(refused)}" if refused else None
        finally:
            self.node.destroy_client(client)

    def close(self) -> None:
        """Shut the node down."""
        self._executor.shutdown(timeout_sec=1.0)
        self._rclpy.try_shutdown(context=self.context)  # wakes the spinning thread
        self._thread.join(timeout=5.0)  # before the interpreter exits (else std::terminate)
        self.node.destroy_node()


class RecorderWatch:
    """The recorder's process and the topics it has recorded a message of (it says so on
    stdout, `heard TOPIC`)."""

    def __init__(self, proc: subprocess.Popen) -> None:
        self.proc = proc
        self.heard: set[str] = set()
        self.error: str | None = None  #: why it stopped recording early, as it says
        self.stopping = False  #: it was told to stop (and records a last 0.3 s)
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._read, daemon=True)
        self._thread.start()

    def _read(self) -> None:
        for line in self.proc.stdout:  # type: ignore[union-attr]
            if line.startswith(HEARD):
                with self._lock:
                    self.heard.add(line[len(HEARD):].strip())
            elif line.startswith(ERROR):
                self.error = line[len(ERROR):].strip()
            elif line.strip() == STOPPING:
                self.stopping = True

    def death(self) -> str | None:
        """How the recorder ended (or was told to stop, by someone else), or None."""
        ended = death(self.proc)
        return ended or ("stopped by a signal" if self.stopping else None)

    def join(self, timeout_s: float = 2.0) -> None:
        """Wait for the end of the recorder's stdout (it has exited)."""
        self._thread.join(timeout=timeout_s)

    def wait_heard(self, topics: list[str], timeout_s: float,
                   going: Callable[[], bool]) -> list[str]:
        """Wait until the recorder has recorded a message of each topic, for at most
        timeout_s and while going(); return the topics it has not."""
        deadline = time.monotonic() + timeout_s
        while True:
            with self._lock:
                missing = [t for t in topics if t not in self.heard]
            if not missing or time.monotonic() > deadline or not going():
                return missing
            time.sleep(0.02)


def _scene_file(args: argparse.Namespace, mcap: Path) -> Path:
    """Validate --scene, or write the generated scene next to the MCAP file."""
    from tamp_planner.scenarios import make_scene
    from tamp_planner.scene import load_scene

    if args.scene:
        load_scene(args.scene)  # raises SceneError / OSError with the reason
        return Path(args.scene).resolve()
    path = mcap.with_suffix(".scene.yaml")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(make_scene(args.scenario, args.seed).to_yaml())
    return path.resolve()


def _stop(proc: subprocess.Popen, timeout_s: float = 5.0) -> None:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def _hold_until_recorded(recorder: RecorderWatch, scene_file: Path, going: Callable[[], bool],
                         timeout_s: float = RECORD_WAIT_S) -> None:
    """Start the planner only once the recorder has recorded the execution node's streams,
    so the MCAP holds the cell as it was before the first command. going(): False stops
    the wait (the execution node died, or an interrupt). The planner itself waits for the
    recorder to match its publishers (its await_recorder parameter)."""
    from tamp_planner.ros import interface
    from tamp_planner.scene import load_scene

    topics = [interface.JOINT_STATES, interface.TOOL_POSE] + [
        interface.body_topic(o.name) for o in load_scene(scene_file).objects]
    missing = recorder.wait_heard(topics, timeout_s, going)
    if missing and going():
        print(f"bringup: warning: after {timeout_s:.0f} s the recorder still does not hear "
              f"{', '.join(missing)}; starting the planner anyway", file=sys.stderr)


def exit_words(code: int) -> str:
    """A process's exit status in words: 'exit status N' or 'killed by SIGNAME'."""
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit status {code}"


def death(proc: subprocess.Popen) -> str | None:
    """How proc ended, in words, or None while it runs."""
    return None if proc.poll() is None else exit_words(proc.returncode)


def supervise(procs: dict[str, Callable[[], str | None]], sup: Supervisor, timeout_s: float,
              interrupted: threading.Event) -> tuple[str, str | None]:
    """Wait for the end of the episode: ('success'|'failed', reason) or ('aborted', why)
    when a process of procs (name -> how it ended, or None while it runs; the recorder
    among them) dies, on an interrupt or timeout."""
    deadline = time.monotonic() + timeout_s
    while True:
        with sup.watch.lock:
            state, values = sup.watch.state, dict(sup.watch.values)
        if state in ("success", "failed"):
            return state, values.get("reason") or None
        if interrupted.is_set():  # before the deaths: Ctrl-C reaches the nodes too
            return "aborted", "interrupted"
        for name, ended in procs.items():
            how = ended()
            if how is not None:
                return "aborted", f"{name} died ({how})"
        if time.monotonic() > deadline:
            return "aborted", f"no result within {timeout_s:.0f} s"
        time.sleep(0.05)


@dataclass
class Episode:
    """One episode of a run: its index, seed, recording and scene file."""

    index: int
    seed: int
    mcap: Path
    scene_file: Path


def with_seed(args: argparse.Namespace, seed: int) -> argparse.Namespace:
    """The command line as one episode of a batch sees it: args with its own seed."""
    return argparse.Namespace(**{**vars(args), "seed": seed})


def episodes(args: argparse.Namespace, stamp: str) -> list[Episode]:
    """The run's episodes: seeds seed .. seed+N-1, one MCAP each (--record PATH, or
    runs/<stamp>.mcap; with N > 1 PATH-<seed>.mcap); scene files are written as needed."""
    base = Path(args.record) if args.record else Path("runs") / f"{stamp}.mcap"
    out = []
    for k in range(args.episodes):
        seed = args.seed + k
        mcap = base if args.episodes == 1 else base.with_name(f"{base.stem}-{seed}{base.suffix}")
        out.append(Episode(k, seed, mcap, _scene_file(with_seed(args, seed), mcap)))
    return out


def proc_stats(pid: int) -> dict[str, float]:
    """A process's pid, resident memory (MB), thread count and open files, from /proc."""
    stats: dict[str, float] = {"pid": pid}
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            key, _, value = line.partition(":")
            if key == "VmRSS":
                stats["rss_mb"] = round(int(value.split()[0]) / 1024, 1)
            elif key == "Threads":
                stats["threads"] = int(value)
        stats["fds"] = len(os.listdir(f"/proc/{pid}/fd"))
    except OSError:
        pass
    return stats


class Stack:
    """The long-lived part of a run (the execution node, the bringup node) and how it
    moves from one episode to the next."""

    def __init__(self, args: argparse.Namespace, env: dict[str, str], sup: Supervisor,
                 interrupted: threading.Event) -> None:
        self.args, self.env, self.sup, self.interrupted = args, env, sup, interrupted
        self.name, self.proc = "", None  # type: ignore[var-annotated]

    def start_or_reset(self, ep: Episode, commands: dict[str, list[str]]) -> str | None:
        """Start the execution node for the first episode, or set the next one up: the sim
        bridge loads the new scene and seed; at the real cell the operator confirms the
        reset. None, or why the batch cannot go on."""
        if self.proc is None:
            self.name, command = next(iter(commands.items()))
            self.proc = subprocess.Popen(command, env=self.env)
            return None
        if self.args.robot == "sim":
            return self.sup.reset_bridge(str(ep.scene_file), ep.seed)
        print(f"episode {ep.index + 1}/{self.args.episodes} (seed {ep.seed}): reset the "
              f"cell to {ep.scene_file}, then press Enter (or type q)", flush=True)
        try:
            answer = input()
        except EOFError:
            return "no operator confirmation of the reset (stdin closed)"
        return "the operator stopped the batch" if answer.strip().lower() == "q" else None

    def stats(self) -> dict[str, dict[str, float]]:
        """Memory, threads and files of the execution node and of bringup itself."""
        return {"execution": proc_stats(self.proc.pid) if self.proc else {},
                "bringup": proc_stats(os.getpid())}

    def stop(self) -> None:
        """Stop the execution node."""
        if self.proc is not None:
            _stop(self.proc)


def run_episode(stack: Stack, ep: Episode, lock: DomainLock) -> tuple[str, str | None,
                                                                      float]:
    """One episode: recorder, execution node (started or reset), planner; supervise;
    stop the planner and the recorder. (outcome, reason, wall s)."""
    args, sup, interrupted = stack.args, stack.sup, stack.interrupted
    commands = node_commands(with_seed(args, ep.seed), ep.scene_file)
    started = time.monotonic()
    sup.watch.clear()
    recorder = RecorderWatch(spawn_recorder(ep.mcap, lock.domain, env=stack.env,
                                            scene=ep.scene_file, stdout=subprocess.PIPE,
                                            text=True))
    planner: subprocess.Popen | None = None
    try:
        why = stack.start_or_reset(ep, commands)
        if why is not None:
            return "aborted", why, time.monotonic() - started
        execution = stack.proc
        _hold_until_recorded(recorder, ep.scene_file,
                             lambda: execution.poll() is None and not interrupted.is_set())
        planner = subprocess.Popen(commands["tamp-planner-node"], env=stack.env)
        outcome, reason = supervise({"recorder": recorder.death, stack.name: lambda: death(
            execution), "tamp-planner-node": lambda: death(planner)}, sup, args.timeout,
                                    interrupted)
    finally:  # the planner first (the source of commands), zeros meanwhile
        if planner is not None and planner.poll() is None:
            planner.send_signal(signal.SIGINT)
        sup.stop_gripper()
        if planner is not None:
            _stop(planner)
        stop_recorder(recorder.proc)
    if outcome == "aborted" and reason.startswith("recorder died"):
        recorder.join()
        if recorder.error:
            reason = f"{reason}: {recorder.error}"
    return outcome, reason, time.monotonic() - started


def run(args: argparse.Namespace) -> int:
    """Start, supervise and stop a run of --episodes episodes; print each one's summary;
    return the exit status (the worst of the episodes'; an abort ends the batch)."""
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S-%f")
    try:
        eps = episodes(args, stamp)
        lock = DomainLock(args.domain)
        node_commands(args, eps[0].scene_file)
    except (OSError, ValueError, RuntimeError) as exc:
        print(f"bringup: error: {exc}", file=sys.stderr)
        return 2
    interrupted = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: interrupted.set())
    sup = Supervisor(lock.domain, sim_time(args))
    stack = Stack(args, node_env(lock.domain), sup, interrupted)
    codes = []
    try:
        for ep in eps:
            outcome, reason, wall = run_episode(stack, ep, lock)
            stats = stack.stats() if args.episodes > 1 else None
            if ep is eps[-1] or outcome == "aborted":  # its last log lines before ours
                stack.stop()
            codes.append(report(with_seed(args, ep.seed), outcome, reason, sup.watch, ep.mcap,
                                wall, stats))
            if outcome == "aborted":
                break
    finally:
        sup.stop_gripper()
        stack.stop()
        sup.close()
        lock.release()
    if len(eps) > 1:
        print(f"bringup: {len(codes)} of {len(eps)} episodes run, "
              f"{sum(c == 0 for c in codes)} succeeded with a complete recording")
    return max(codes, key=lambda c: (c == 3, c == 4, c == 1, c))


def run_record(args: argparse.Namespace, outcome: str, reason: str | None, watch: Watch,
               mcap: Path, wall_s: float) -> dict[str, Any]:
    """The run's record: the planner's EpisodeResult (the fields of `tamp episode --json`)
    from its final status, or, where the run ended without one, what the status said so
    far; plus the run's own fields robot, mcap and wall_time_s."""
    from tamp_planner.config import parse_uncertainty
    from tamp_planner.episode import EpisodeResult

    values = watch.values
    if "result" in values:
        record = EpisodeResult.from_dict(json.loads(values["result"])).to_dict()
    else:
        total = float(values.get("elapsed_s", 0.0))
        planning = float(values.get("planning_time_s", 0.0))
        record = EpisodeResult(
            scenario=args.scenario, planner=args.planner,
            uncertainty_b=parse_uncertainty(args.uncertainty), seed=args.seed, success=False,
            failure=reason if outcome == "aborted" else (reason or outcome),
            n_actions=int(values.get("n_actions", 0)), action_speeds=[], total_time_s=total,
            planning_time_s=planning, execution_time_s=total - planning,
            scene="").to_dict()
    # the planner is never told the reality; the record of a simulated cell says which
    record.update(robot=args.robot, mcap=str(mcap.resolve()), wall_time_s=round(wall_s, 2),
                  reality=args.reality if args.robot == "sim" else "real cell")
    if outcome == "aborted":
        record.update(success=False, failure=reason)
    return record


def report(args: argparse.Namespace, outcome: str, reason: str | None, watch: Watch,
           mcap: Path, wall_s: float, stats: dict[str, dict[str, float]] | None = None) -> int:
    """Check the recording of a finished episode (`check_recording`, at the dt and command
    rate the planner's status gives), print the run's summary (and its record as the JSON
    last line, with `recording`: [] or its problems); return the exit status (4: the
    episode ended but its recording misses part of it)."""
    record = run_record(args, outcome, reason, watch, mcap, wall_s)
    problems = (check_recording(mcap, record["n_actions"], float(watch.values["dt"]),
                                float(watch.values["command_rate_hz"]))
                if outcome in ("success", "failed") else [])
    record["recording"] = problems
    if stats is not None:  # a batch: the long-lived processes after this episode
        record["processes"] = stats
    for line in problems:
        print(f"bringup: error: the recording misses part of the run: {line}",
              file=sys.stderr)
    word = "SUCCESS" if record["success"] else f"FAILED ({record['failure']})"
    print(f"{args.scenario} seed {args.seed}, {args.planner} on {args.robot}: {word}: "
          f"{record['n_actions']} actions, {record['total_time_s']:.2f} s "
          f"(the robot waited {record['planning_time_s']:.2f} s for the planner, "
          f"{100 * record['planning_time_s'] / max(record['total_time_s'], 1e-9):.0f}%; "
          f"planning work {record.get('planning_compute_s', 0.0):.2f} s)")
    print(f"recorded to {record['mcap']}")
    if args.json:
        print(json.dumps(record))
    if outcome == "aborted":
        return 3
    if problems:
        return 4
    return 0 if record["success"] else 1


def main(argv: list[str] | None = None) -> int:
    """Entry point."""
    return run(parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
