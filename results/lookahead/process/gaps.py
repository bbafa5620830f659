"""One line for a bringup run: outcome, actions, total and execution (s), their ratio, and
the largest gap (ms) between consecutive /tamp/cmd_vel commands in its MCAP, over the
whole run and from its first /tamp/plan (the first decision) on.

    python results/lookahead/process/gaps.py SUMMARY.json RUN.mcap
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from tamp_bringup.recording_check import read_run_with_cuts


def _largest_gap_ms(stamps: list[int]) -> float:
    """The largest gap (ms) between consecutive stamps (ns); 0 for fewer than two."""
    return max((b - a for a, b in zip(stamps, stamps[1:], strict=False)), default=0) / 1e6


def main(summary_path: str, mcap: str) -> str:
    s = json.loads(Path(summary_path).read_text())
    _, plans, commands, _, _ = read_run_with_cuts(Path(mcap))
    stamps = [t for t, _ in commands]
    gap_ms = _largest_gap_ms(stamps)
    after_ms = _largest_gap_ms([t for t in stamps if plans and t >= plans[0]])
    total, execution = s["total_time_s"], s["execution_time_s"]
    return (f"{'success' if s['success'] else s['failure']}, {s['n_actions']} actions, "
            f"total {total:.2f} s, execution {execution:.2f} s, ratio {total / execution:.2f}, "
            f"largest command gap {gap_ms:.0f} ms ({after_ms:.0f} ms after the first decision)")


if __name__ == "__main__":
    print(main(*sys.argv[1:3]))
