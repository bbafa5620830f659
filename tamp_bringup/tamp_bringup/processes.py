"""The processes of a run: the ROS domain it holds, each child's environment and command
line, and how a process ended, in words."""

from __future__ import annotations

import argparse
import fcntl
import os
import shutil
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

from tamp_planner.ros.params_example import scheme_of
from tamp_planner.ros.runner import use_stack_middleware

from .record import NODE_NAME as RECORDER_NODE

DOMAIN_IDS = range(1, 102)  #: ids a run may take (ROS 2 allows 0-101 on Linux)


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
    """Environment of every child: our domain, localhost discovery, message definitions,
    Fast DDS's publication mode (`runner.use_stack_middleware`, unless one is set)."""
    env = dict(os.environ)
    use_stack_middleware(env)
    env["ROS_DOMAIN_ID"] = str(domain)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.setdefault("AMENT_PREFIX_PATH", sys.prefix)
    env["PYTHONUNBUFFERED"] = "1"
    return env


def executable(name: str) -> str:
    """A console script of this environment (next to the interpreter), or on PATH."""
    local = Path(sys.executable).with_name(name)
    found = str(local) if local.exists() else shutil.which(name)
    if found is None:
        raise FileNotFoundError(f"{name} is not installed (run `make env`)")
    return found


def sim_time(args: argparse.Namespace) -> bool:
    """Whether the run's nodes go by the sim bridge's /clock (sim, off real time)."""
    return args.robot == "sim" and args.real_time_factor != 1.0


def node_params(args: argparse.Namespace, scene_file: Path) -> dict[str, list[tuple[str, str]]]:
    """executable -> the parameters bringup gives that node itself, (name, value as on the
    command line): the execution node's first, then the planner node's."""
    settings = [tuple(item.split("=", 1)) for item in args.param]
    physics = [pair for pair in settings if pair[0].startswith("physics.")]
    planner = [("scene_file", scene_file), ("planner", args.planner),
               ("uncertainty", args.uncertainty), ("seed", args.seed),
               ("use_sim_time", str(sim_time(args)).lower()),
               ("await_recorder", RECORDER_NODE), *settings]
    if args.robot == "sim":  # the same seed: its execution streams (tamp_planner.streams)
        execution = ("tamp-sim-bridge", [
            ("scene_file", scene_file), ("seed", args.seed), ("uncertainty", args.uncertainty),
            ("real_time_factor", args.real_time_factor), ("reality", args.reality), *physics])
    else:
        execution = ("tamp-ur5-driver", [
            ("robot_ip", args.robot_ip), ("mocap_server", args.mocap_server),
            ("scene_file", scene_file),
            *([("calibration_file", args.calibration)] if args.calibration else [])])
    named = {execution[0]: execution[1], "tamp-planner-node": planner}
    return {exe: [(name, str(value)) for name, value in pairs] for exe, pairs in named.items()}


def node_commands(args: argparse.Namespace, scene_file: Path) -> dict[str, list[str]]:
    """name -> command line of the execution node and the planner node: `--ros-args`, and
    bringup's own values as `-p NAME:=VALUE`. With --params-file, the file comes first and
    each value of bringup's follows it twice, as `-p NAME:=VALUE` and `-p NODE:NAME:=VALUE`:
    rcl applies a node's sections in the order they first appear, the later winning, and the
    two are the file's `/**` and the node's own section, so bringup's values win wherever
    those stand in the file (`params_file.check_params_file` refuses a file where another
    wildcard section would take them over)."""
    path = getattr(args, "params_file", None)
    given = [] if path is None else ["--params-file", str(Path(path).resolve())]
    commands = {}
    for exe, pairs in node_params(args, scene_file).items():
        node = scheme_of(exe).node_name
        prefixes = [""] if path is None else ["", f"{node}:"]
        commands[exe] = [executable(exe), "--ros-args", *given,
                         *(w for name, value in pairs for prefix in prefixes
                           for w in ("-p", f"{prefix}{name}:={value}"))]
    return commands


def stop_process(proc: subprocess.Popen, timeout_s: float = 5.0) -> None:
    """SIGINT proc and wait timeout_s for it to end; SIGKILL it after that."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()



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

