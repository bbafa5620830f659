"""Check a run's recording from the MCAP alone: is the evidence of the episode all there?

Library: `check_recording(path, n_actions, dt, rate_hz)` returns the problems found (an
empty list: complete). Script::

    python bringup_scripts/recording_check.py RUN.mcap --actions N [--dt 0.5] [--rate 50]

What "complete" means (for a run whose planner reported N executed actions):
- `/tamp/status` reaches a final state (success or failed);
- `/tamp/plan` holds at least one message per decision (N);
- `/tamp/cmd_vel` covers every executed action at the command rate: after each of the
  first N `/tamp/plan` messages (and before the next) at least COVERAGE x dt x rate
  non-zero commands were recorded, unless a status in that window says the planner cut
  the action short (`action aborted: ...` or `action skipped: ...`: its motion capture
  failed), which is the run's story, not a hole in its record.

"After" and "before" go by the planner's own header stamps (its node clock: sim time off
real time), not by when the recorder received the messages: a recorder that stalled for
a moment drains its subscriptions one topic after another, and logged the next plans
before the last action's commands (at --real-time-factor 3 on a loaded machine: "1
commands for action 1" of a whole run). An unstamped message goes by its log time.

It reads with mcap_ros2's decoder (no rclpy, no graph). A truncated file is read up to
where it ends, and says so. Exit status of the script: 0 complete, 1 incomplete, 2 the
file cannot be read.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mcap.exceptions import McapError

from tamp_planner.recording import Recording
from tamp_planner.ros.execution import CUT_SHORT  # an action the planner cut short
from tamp_planner.topics import CMD_VEL, FINAL, PLAN, STATUS, status_values

#: Share of an action's dt x rate commands that must be in the recording. chosen: the
#: node streams at its timer's rate, which a loaded machine stretches by a few percent.
#: An action the planner cut short says so in its status and is not counted (CUT_SHORT).
COVERAGE = 0.8


def _status_state(msg: object) -> tuple[str, str] | None:
    """(state, reason) of a /tamp/status message, or None if it is not the planner's."""
    values = status_values(msg)
    return (values["state"], values.get("reason", "")) if "state" in values else None


def _stamp_ns(header: object, log_time: int) -> int:
    """A message's header stamp (ns), or its log time (ns) if it is unstamped (zero)."""
    stamp = header.stamp
    ns = stamp.sec * 1_000_000_000 + stamp.nanosec
    return ns if ns else log_time


def read_run_with_cuts(path: Path) -> tuple[list[str], list[int], list[tuple[int, bool]],
                                            list[int], bool]:
    """(status states in order, /tamp/plan stamps (ns), /tamp/cmd_vel (stamp ns,
    non-zero), the stamps (ns) of the statuses that say an action was cut short by the
    planner itself (`action aborted: ...`, `action skipped: ...`: its motion capture
    failed), truncated) of a recording; stamps as `_stamp_ns`."""
    cuts: list[int] = []
    states: list[str] = []
    plans: list[int] = []
    commands: list[tuple[int, bool]] = []
    recording = Recording(path)
    for topic, log_time, decoded in recording.messages([PLAN, STATUS, CMD_VEL]):
        if topic == STATUS:
            status = _status_state(decoded)
            if status is not None:
                states.append(status[0])
                if status[1].startswith(CUT_SHORT):
                    cuts.append(_stamp_ns(decoded.header, log_time))
        elif topic == PLAN:
            plans.append(_stamp_ns(decoded.markers[0].header, log_time) if decoded.markers
                         else log_time)
        else:
            t = decoded.twist
            commands.append((_stamp_ns(decoded.header, log_time),
                             any(v != 0.0 for v in (t.linear.x, t.linear.y, t.angular.z))))
    plans.sort()
    commands.sort()
    return states, plans, commands, sorted(cuts), recording.truncated


def _windows(plans: list[int], n_actions: int) -> list[tuple[int, int]]:
    """[start, end) (stamps, ns) of each executed action: from its plan to the next (the
    first n_actions plans, as far as they go; the last open-ended)."""
    bounds = plans[:n_actions] + [2**63]
    return list(zip(bounds[:-1], bounds[1:], strict=True))


def cut_short(plans: list[int], cuts: list[int], n_actions: int) -> list[bool]:
    """Per executed action (`_windows`), whether a status in its window says the planner
    cut it short (`read_run_with_cuts`' plans and cuts, stamps in ns)."""
    return [any(start <= t < end for t in cuts) for start, end in _windows(plans, n_actions)]


def check_recording(path: str | Path, n_actions: int, dt: float = 0.5,
                    rate_hz: float = 50.0) -> list[str]:
    """The problems of a run's recording whose planner executed n_actions (see the module
    docstring); [] if it is complete."""
    path = Path(path)
    try:
        states, plans, commands, cuts, truncated = read_run_with_cuts(path)
    except (OSError, McapError, ValueError) as exc:
        return [f"{path}: cannot read: {exc}"]
    problems = [f"{path} ends early (truncated)"] if truncated else []
    if not states:
        problems.append(f"no {STATUS} at all")
    elif not any(s in FINAL for s in states):
        problems.append(f"{STATUS} never reaches a final state (last: {states[-1]})")
    if len(plans) < n_actions:
        problems.append(f"{PLAN} holds {len(plans)} messages for {n_actions} decisions")
    need = COVERAGE * dt * rate_hz
    windows = zip(_windows(plans, n_actions), cut_short(plans, cuts, n_actions), strict=True)
    for k, ((start, end), cut) in enumerate(windows):
        if cut:
            continue  # the planner cut this action short, and its status says why
        moving = sum(1 for t, m in commands if m and start <= t < end)
        if moving < need:
            problems.append(f"{CMD_VEL} has {moving} commands for action {k + 1} "
                            f"(needs {need:.0f} of {dt * rate_hz:.0f})")
    return problems


def main(argv: list[str] | None = None) -> int:
    """Entry point."""
    p = argparse.ArgumentParser(description="Check that a run's MCAP holds its episode.")
    p.add_argument("mcap", type=Path)
    p.add_argument("--actions", type=int, required=True, help="executed actions of the run")
    p.add_argument("--dt", type=float, default=0.5, help="action duration (s)")
    p.add_argument("--rate", type=float, default=50.0, help="command rate (Hz)")
    args = p.parse_args(argv)
    if not args.mcap.is_file():
        print(f"recording_check: error: no file {args.mcap}", file=sys.stderr)
        return 2
    problems = check_recording(args.mcap, args.actions, args.dt, args.rate)
    for line in problems:
        print(f"recording_check: {line}", file=sys.stderr)
    if not problems:
        print(f"{args.mcap}: complete")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
