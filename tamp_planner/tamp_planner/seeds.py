"""The two seed ranges, named in one place (the evidence rules of docs/results.md).

Every constant tuned so far was tuned on tuning seeds; every result reported in the docs
or a closing note comes from evaluation seeds, which no tuning ever saw. A scene's seed is
also its episode's seed (`tamp_planner.streams`).
"""

from __future__ import annotations

EVALUATION_FIRST = 100_000  #: evaluation seeds are EVALUATION_FIRST and up; below: tuning


def kind(seed: int) -> str:
    """'tuning' or 'evaluation'."""
    return "evaluation" if seed >= EVALUATION_FIRST else "tuning"
