"""A sweep's records: what identifies one, the cell it counts in, and reading them.

A record is the `EpisodeResult` of an episode (`tamp episode --json`) plus the sweep's
fields: `level`, `scene_seed`, `seeds` (tuning or evaluation), `reality` and `settings`.
Its identity (`Key`) says which job of a sweep made it, so that a resumed sweep skips it;
its cell (`Cell`) is the row of a table it counts in.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, NamedTuple, TypedDict

from .episode import legacy


class Record(TypedDict, total=False):
    """One line of a sweep's results.jsonl: an `EpisodeResult`'s fields (times in s,
    speeds in m/s, distances in m) and the sweep's own. Older records may lack the newer
    keys (`reality`, `settings`, the per-decision and per-action lists, `goal_size_m`, the
    time limit's clock and work totals); `cell` and `key` read them so, `adaptivity` says
    where they are missing, and `report` names a clock only where records have one."""

    scenario: str  #: the scene generator (push-high, ...)
    planner: str  #: tampc, uampc or mpc
    uncertainty_b: float  #: the planner's b
    seed: int
    success: bool
    failure: str | None  #: dropped, timeout, grasp_missed; None on success
    n_actions: int
    action_speeds: list[float]
    total_time_s: float
    planning_time_s: float
    execution_time_s: float
    decision_times_s: list[float]
    final_goal_distance_m: float
    scene: str
    dropped_objects: list[str]
    reality: str  #: a preset name or a reality file
    planning_compute_s: float
    decision_compute_s: list[float]
    decision_steps: list[int]
    repairs: list[str]
    prediction_errors_m: list[float | None]
    unsafe_shares: list[float | None]  #: per decision, the chance constraint's share
    #: per action (m), on the observation it was decided on: the target's remaining
    #: distance from done, and its margins to the table's edge along the action's planar
    #: direction and sideways of it (None for a zero-velocity action);
    #: `episode.action_geometry`
    action_goal_distances_m: list[float]
    action_edge_margins_m: list[float | None]
    action_side_margins_m: list[float | None]
    goal_size_m: float | None  #: the task's goal radius (clutter: hand tolerance), m
    #: the time limit (s) and the clock it read: "wall" (the robot's waits as measured; a
    #: record without the field was judged on it) or "work" (`tamp_planner.workclock`)
    time_limit_s: float
    time_limit_clock: str
    work_rate_steps_per_s: float | None  #: the work clock's rate (steps/s), if one was known
    work_total_s: float | None  #: planning on the work clock plus execution (s)
    decision_work_s: list[float]  #: per decision, its wait on the work clock (s)
    #: per decision, when (s since the action before it began) its observation came at
    #: rest (`lookahead_at_rest`); None: at t_rest's end, or the first; absent: older
    decision_rest_s: list[float | None]
    decision_prepared_steps: list[int]  #: per decision, its steps simulated beforehand
    action_execution_s: list[float]  #: per action, its time with its settling (s)
    level: str  #: the uncertainty level's name (or a calibration file)
    scene_seed: int
    config_hash: str  #: `study.config_hash` of the planner's settings
    seeds: str  #: tuning or evaluation
    settings: dict[str, Any]  #: `tamp sweep --set` on top of the task's settings


class Cell(NamedTuple):
    """The row of a table a record counts in."""

    scenario: str
    planner: str
    level: str  #: the uncertainty level's name, or a calibration file
    reality: str  #: a preset name or a reality file


class Key(NamedTuple):
    """What identifies a record in a sweep: its cell and its scene's seed."""

    scenario: str
    planner: str
    level: str
    scene_seed: int
    reality: str


def cell(record: Record) -> Cell:
    """The cell of a record (records older than realities are of the exact one)."""
    return Cell(record["scenario"], record["planner"], record["level"],
                record.get("reality", "exact"))


def key(record: Record) -> Key:
    """The identity of a record in its sweep."""
    c = cell(record)
    return Key(c.scenario, c.planner, c.level, int(record["scene_seed"]), c.reality)


def parse_records(text: str) -> list[Record]:
    """The records of a results.jsonl's text, in today's names (`episode.legacy`); a torn
    line (killed mid-write) is ignored."""
    records = []
    for line in text.splitlines():
        try:
            records.append(legacy(json.loads(line)))
        except json.JSONDecodeError:
            continue
    return records


def load_results(path: Path) -> list[Record]:
    """The records of a results.jsonl file; [] if there is none."""
    return parse_records(path.read_text()) if path.exists() else []
