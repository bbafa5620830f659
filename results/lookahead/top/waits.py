"""The waits of results/lookahead/top's cells, one markdown row per directory: success, the
robot's wait as a share of total time (pooled over the episodes, and the median episode's),
the median wait of a re-evaluation and of the first decision (s), the median total time (s),
and how the prepared decisions were repaired.

Usage, from the repository root:  .venv/bin/python results/lookahead/top/waits.py DIR...
(each DIR a `tamp sweep --out`; its results.jsonl, or results.jsonl.gz)."""

from __future__ import annotations

import gzip
import json
import statistics as st
import sys
from collections import Counter
from pathlib import Path


def _records(d: Path) -> list[dict]:
    plain, packed = d / "results.jsonl", d / "results.jsonl.gz"
    text = plain.read_text() if plain.is_file() else gzip.decompress(packed.read_bytes()).decode()
    return [json.loads(line) for line in text.splitlines() if line.strip()]


def row(d: Path) -> str:
    """One table row of sweep directory d."""
    rs = _records(d)
    waits = [(k, w) for r in rs for k, w in zip(r["repairs"], r["decision_times_s"], strict=True)]
    ree = [w for k, w in waits if k == "re-evaluated"] or [0.0]
    first = [w for k, w in waits if k == "first"]
    repairs = Counter(k for k, _ in waits if k != "first")
    pooled = sum(r["planning_time_s"] for r in rs) / sum(r["total_time_s"] for r in rs)
    median = st.median(r["planning_time_s"] / r["total_time_s"] for r in rs)
    kinds = ", ".join(f"{repairs[k]} {k}" for k in ("kept", "re-evaluated", "re-planned"))
    return (f"| {d.name} | {sum(r['success'] for r in rs)}/{len(rs)} | {pooled:.1%} | "
            f"{median:.1%} | {st.median(ree):.3f} | {st.median(first):.3f} | "
            f"{st.median(r['total_time_s'] for r in rs):.2f} | {kinds} |")


def main(argv: list[str]) -> int:
    """Entry point."""
    print("| cell | success | wait share (pooled) | wait share (median episode) | "
          "re-evaluation wait (median, s) | first decision (median, s) | total time "
          "(median, s) | repairs |")
    print("|---|---|---|---|---|---|---|---|")
    for d in argv:
        print(row(Path(d)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
