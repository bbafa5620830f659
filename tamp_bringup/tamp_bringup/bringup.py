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

This module is the command line and the batch loop (`run`); the rest is in `processes`
(domains, child commands), `supervisor` (bringup's own node, the wait for the end),
`recorder_watch`, `episodes` (one episode from start to stop) and `summary` (the record,
the recording check, the exit status). `--check` runs the preflight instead (`preflight`:
connect to everything a run needs, move nothing; exit 0 all ok, 3 any failed).
"""


from __future__ import annotations

import argparse
import signal
import sys
import threading
from datetime import datetime

from tamp_planner.cliargs import OneLineParser

from .episodes import Stack, episodes, run_episode, with_seed
from .live import DEFAULT_HOST, DEFAULT_PORT, LiveError, announce, check_free, parse_address
from .params_file import check_params_file
from .processes import DOMAIN_IDS, DomainLock, node_commands, node_env, sim_time
from .summary import report
from .supervisor import Supervisor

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
    p.add_argument("--params-file", metavar="FILE",
                   help="a ROS 2 parameter file for every node (sections by node name: "
                        "tamp_planner, tamp_sim_bridge, tamp_ur5_driver, /** for all), checked "
                        "before any starts; bringup's own flags (and their defaults) are "
                        "given after it and win")
    p.add_argument("--episodes", type=int, default=1, metavar="N",
                   help="run N episodes, seeds seed..seed+N-1, one MCAP each, in one bringup "
                        "(the sim bridge resets between them; at the real cell the operator "
                        "confirms each reset on stdin)")
    p.add_argument("--live", nargs="?", const=f"{DEFAULT_HOST}:{DEFAULT_PORT}", default=None,
                   metavar="[HOST:]PORT",
                   help="watch the run live in Foxglove (Open connection, ws://HOST:PORT): "
                        f"a read-only server of every topic (default {DEFAULT_HOST}:"
                        f"{DEFAULT_PORT}; another host must be named, and is warned about)")
    p.add_argument("--json", action="store_true",
                   help="print the run's record (EpisodeResult + mcap, robot, wall_time_s) "
                        "as the last line")
    p.add_argument("--check", action="store_true",
                   help="preflight: connect to everything a run needs and move nothing (ur5: "
                        "controller, control program, RTDE rate, gripper, Motive and the "
                        "bodies, calibration, ROS domain; sim: the bridge's streams, the "
                        "scene); a line per check; exit 0 all ok, 3 any failed")
    p.add_argument("--check-seconds", type=float, default=3.0, metavar="S",
                   help="--check: how long each rate is measured (default 3 s)")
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
    if not 0.2 <= args.check_seconds <= 60:
        p.error("--check-seconds must be in 0.2..60")
    if args.episodes < 1:
        p.error("--episodes must be >= 1")
    if not 0 < args.timeout < float("inf"):
        p.error("--timeout must be a finite number > 0")
    if args.live is not None:
        try:
            parse_address(args.live)
        except LiveError as exc:
            p.error(f"--live: {exc}")
    return args



def run(args: argparse.Namespace) -> int:
    """Start, supervise and stop a run of --episodes episodes; print each one's summary;
    return the exit status (the worst of the episodes'; an abort ends the batch)."""
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S-%f")
    try:
        eps = episodes(args, stamp)
        lock = DomainLock(args.domain)
        node_commands(args, eps[0].scene_file)
        for line in check_params_file(args, eps[0].scene_file):
            print(f"bringup: warning: {line}", file=sys.stderr)
    except (OSError, ValueError, RuntimeError) as exc:
        print(f"bringup: error: {exc}", file=sys.stderr)
        return 2
    if args.live is not None:
        host, port = parse_address(args.live)  # checked by parse_args
        try:
            check_free(host, port)
        except LiveError as exc:
            print(f"bringup: error: {exc}", file=sys.stderr)
            return 2
        announce(host, port, tool="bringup")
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



def main(argv: list[str] | None = None) -> int:
    """Entry point."""
    args = parse_args(argv)
    if args.check:  # the preflight (preflight.py): nothing else starts
        from .preflight import run_check

        return run_check(args)
    return run(args)


if __name__ == "__main__":
    sys.exit(main())
