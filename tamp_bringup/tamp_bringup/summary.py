"""What bringup says of a finished episode: its record (the planner's EpisodeResult and the
run's own fields), the check of its recording, the summary line and the exit status."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from .recording_check import check_recording
from .supervisor import Watch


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

