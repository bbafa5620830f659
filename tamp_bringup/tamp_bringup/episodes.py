"""The episodes of a run: their seeds, recordings and scene files, the long-lived part of
the stack (execution node, bringup's node), and one episode from start to stop."""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from .processes import DomainLock, death, node_commands, proc_stats, stop_process
from .record import spawn_recorder, stop_recorder
from .recorder_watch import RecorderWatch, hold_until_recorded
from .supervisor import Supervisor, supervise


def scene_file_for(args: argparse.Namespace, mcap: Path) -> Path:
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
        out.append(Episode(k, seed, mcap, scene_file_for(with_seed(args, seed), mcap)))
    return out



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
            stop_process(self.proc)


def run_episode(stack: Stack, ep: Episode, lock: DomainLock) -> tuple[str, str | None,
                                                                      float]:
    """One episode: recorder, execution node (started or reset), planner; supervise;
    stop the planner and the recorder. (outcome, reason, wall s)."""
    args, sup, interrupted = stack.args, stack.sup, stack.interrupted
    commands = node_commands(with_seed(args, ep.seed), ep.scene_file)
    started = time.monotonic()
    sup.watch.clear()
    recorder = RecorderWatch(spawn_recorder(ep.mcap, lock.domain, env=stack.env,
                                            scene=ep.scene_file, live=args.live,
                                            stdout=subprocess.PIPE,
                                            text=True))
    planner: subprocess.Popen | None = None
    try:
        why = stack.start_or_reset(ep, commands)
        if why is not None:
            return "aborted", why, time.monotonic() - started
        execution = stack.proc
        hold_until_recorded(recorder, ep.scene_file,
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
            stop_process(planner)
        stop_recorder(recorder.proc)
    if outcome == "aborted" and reason.startswith("recorder died"):
        recorder.join()
        if recorder.error:
            reason = f"{reason}: {recorder.error}"
    return outcome, reason, time.monotonic() - started

