"""The waits of sweep cells on the work clock (each decision's physics steps at the bench's
unloaded rate, which load does not change), one markdown row per directory: success, the
robot's wait as a share of total time (pooled over the episodes, and the median episode's),
the first decision's wait and a re-evaluation's (median, s), the share of the repairs
(re-evaluated or re-planned) that the robot did not wait for at all, the median total time
(s), how the prepared decisions were repaired, and how soon after the push's end the
objects rested where the repair began at rest (`decision_rest_s` less dt; median and 90th
percentile, s; and how many actions they did not rest within t_rest).

Usage, from the repository root:  .venv/bin/python results/lookahead/rest/waits.py DIR...
(each DIR a `tamp sweep --out` run on the work clock; its results.jsonl or .jsonl.gz)."""

from __future__ import annotations

import gzip
import statistics as st
import sys
from collections import Counter
from pathlib import Path

from tamp_planner.markdown import table
from tamp_planner.records import parse_records

DT = 0.5  #: s, an action's duration (`PlannerConfig.dt`)


HEADER = ("cell", "success", "wait share (pooled)", "wait share (median episode)",
          "first decision (median, s)", "re-evaluation wait (median, s)",
          "repairs not waited for", "total time (median, s)", "repairs",
          "rest after the push (median, p90 s)")


def _records(d: Path) -> list[dict]:
    plain, packed = d / "results.jsonl", d / "results.jsonl.gz"
    text = plain.read_text() if plain.is_file() else gzip.decompress(packed.read_bytes()).decode()
    return parse_records(text)


def row(d: Path) -> list[str]:
    """One table row of sweep directory d."""
    rs = _records(d)
    waits = [(k, w) for r in rs for k, w in zip(r["repairs"], r["decision_work_s"], strict=True)]
    ree = [w for k, w in waits if k == "re-evaluated"] or [0.0]
    first = [w for k, w in waits if k == "first"]
    repaired = [w for k, w in waits if k in ("re-evaluated", "re-planned")]
    hidden = sum(w == 0.0 for w in repaired) / max(1, len(repaired))
    repairs = Counter(k for k, _ in waits if k != "first")
    planning = [r["work_total_s"] - r["execution_time_s"] for r in rs]
    pooled = sum(planning) / sum(r["work_total_s"] for r in rs)
    median = st.median(p / r["work_total_s"] for p, r in zip(planning, rs, strict=True))
    kinds = ", ".join(f"{repairs[k]} {k}" for k in ("kept", "re-evaluated", "re-planned"))
    return [f"{d.parent.name}/{d.name}", f"{sum(r['success'] for r in rs)}/{len(rs)}",
            f"{pooled:.1%}", f"{median:.1%}", f"{st.median(first):.3f}",
            f"{st.median(ree):.3f}", f"{hidden:.0%}",
            f"{st.median(r['work_total_s'] for r in rs):.2f}", kinds, _rests(rs)]


def _rests(rs: list[dict]) -> str:
    """How soon after the push's end (s) the objects rested, median and 90th percentile, and
    how many actions they did not rest within t_rest; "–" where no repair began at rest."""
    rests = [t for r in rs for t in (r.get("decision_rest_s") or [None])[1:]]
    after = sorted(t - DT for t in rests if t is not None)
    if not after:
        return "–"
    p90 = after[min(len(after) - 1, int(0.9 * len(after)))]
    return f"{st.median(after):.3f}, {p90:.3f} ({sum(t is None for t in rests)} not)"


def main(argv: list[str]) -> int:
    """Entry point."""
    print(table(HEADER, [row(Path(d)) for d in argv]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
