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
    """Environment of every child: our domain, localhost discovery, message definitions."""
    env = dict(os.environ)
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


def node_commands(args: argparse.Namespace, scene_file: Path) -> dict[str, list[str]]:
    """name -> command line of the execution node and the planner node."""
    settings = [("-p", item.replace("=", ":=", 1)) for item in args.param]
    physics = [pair for pair in settings if pair[1].startswith("physics.")]
    planner = [executable("tamp-planner-node"), "--ros-args",
               "-p", f"scene_file:={scene_file}", "-p", f"planner:={args.planner}",
               "-p", f"uncertainty:={args.uncertainty}", "-p", f"seed:={args.seed}",
               "-p", f"use_sim_time:={str(sim_time(args)).lower()}",
               "-p", f"await_recorder:={RECORDER_NODE}",
               *(word for pair in settings for word in pair)]
    if args.robot == "sim":  # the same seed: its execution streams (tamp_planner.streams)
        execution = [executable("tamp-sim-bridge"), "--ros-args",
                     "-p", f"scene_file:={scene_file}", "-p", f"seed:={args.seed}",
                     "-p", f"uncertainty:={args.uncertainty}",
                     "-p", f"real_time_factor:={args.real_time_factor}",
                     "-p", f"reality:={args.reality}",
                     *(word for pair in physics for word in pair)]
        return {"tamp-sim-bridge": execution, "tamp-planner-node": planner}
    execution = [executable("tamp-ur5-driver"), "--ros-args",
                 "-p", f"robot_ip:={args.robot_ip}", "-p", f"mocap_server:={args.mocap_server}",
                 "-p", f"scene_file:={scene_file}"]
    if args.calibration:
        execution += ["-p", f"calibration_file:={args.calibration}"]
    return {"tamp-ur5-driver": execution, "tamp-planner-node": planner}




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

