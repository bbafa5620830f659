"""A sweep's records: what identifies one, the cell it counts in, and reading them.

A record is the `EpisodeResult` of an episode (`tamp episode --json`) plus the sweep's
fields: `level`, `scene_seed`, `seeds` (tuning or evaluation), `reality` and `settings`.
Its identity (`Key`) says which job of a sweep made it, so that a resumed sweep skips it;
its cell (`Cell`) is the row of a table it counts in.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import NamedTuple

from .episode import legacy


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


def cell(record: dict) -> Cell:
    """The cell of a record (records older than realities are of the exact one)."""
    return Cell(record["scenario"], record["planner"], record["level"],
                record.get("reality", "exact"))


def key(record: dict) -> Key:
    """The identity of a record in its sweep."""
    c = cell(record)
    return Key(c.scenario, c.planner, c.level, int(record["scene_seed"]), c.reality)


def parse_records(text: str) -> list[dict]:
    """The records of a results.jsonl's text, in today's names (`episode.legacy`); a torn
    line (killed mid-write) is ignored."""
    records = []
    for line in text.splitlines():
        try:
            records.append(legacy(json.loads(line)))
        except json.JSONDecodeError:
            continue
    return records


def load_results(path: Path) -> list[dict]:
    """The records of a results.jsonl file; [] if there is none."""
    return parse_records(path.read_text()) if path.exists() else []
