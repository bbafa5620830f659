"""The waits of sweep cells on the work clock (each decision's physics steps at the bench's
unloaded rate, which load does not change), one markdown row per directory: success, the
robot's wait as a share of total time (pooled over the episodes, and the median episode's),
the first decision's wait, any decision's and a re-evaluation's (median, s), the share of
the repairs (re-evaluated or re-planned) that the robot did not wait for at all, the
median total time (s), how the prepared decisions were repaired, and how soon after the
push's end the objects rested where the repair began at rest (`decision_rest_s` less dt;
median and 90th percentile, s; and how many actions they did not rest within t_rest).

Usage, from the repository root:
  .venv/bin/python results/lookahead/rest/waits.py [--threads N] DIR...
(each DIR a `tamp sweep --out` run on the work clock; its results.jsonl or .jsonl.gz).
--threads N: the waits at the rate of DIR/bench.json for N planning threads (2: one
episode on both cores of the 2-core machine) instead of the rate the sweep ran at,
recomputed per decision from its steps, prepared steps, rest time and the action before
it (`workclock.work_wait`; records with action_execution_s)."""

from __future__ import annotations

import statistics as st
import sys
from collections import Counter
from pathlib import Path

from tamp_planner.config import PlannerConfig
from tamp_planner.markdown import table
from tamp_planner.report import load_records
from tamp_planner.workclock import BENCH_FILE, rate_for, rates_of, work_wait

HEADER = ("cell", "success", "wait share (pooled)", "wait share (median episode)",
          "first decision (median, s)", "wait per decision (median, s)",
          "re-evaluation wait (median, s)",
          "repairs not waited for", "total time (median, s)", "repairs",
          "rest after the push (median, p90 s)")


def rewait(r: dict, rate: float) -> dict:
    """Record r with its work-clock waits and total at `rate` steps/s. SystemExit for a
    record without the fields this needs."""
    missing = {"decision_prepared_steps", "action_execution_s"} - set(r)
    if missing:
        raise SystemExit(f"--threads: seed {r['seed']}'s record has no {', '.join(missing)}"
                         " (records before they were written)")
    steps, prepared = r["decision_steps"], r["decision_prepared_steps"]
    rests, executed = r["decision_rest_s"], [0.0, *r["action_execution_s"]]
    waits = [work_wait(steps[i], prepared[i], executed[i], rate, rests[i])
             for i in range(len(steps))]
    return dict(r, decision_work_s=waits, work_total_s=sum(waits) + r["execution_time_s"])


def row(d: Path, threads: int | None = None) -> list[str]:
    """One table row of sweep directory d (at the rate for `threads`, if given)."""
    rs = load_records(d)
    if threads is not None:
        rates = rates_of(d / BENCH_FILE, threads)
        rs = [rewait(r, rate_for(rates, r["planner"], r["scenario"])) for r in rs]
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
            f"{st.median(w for _, w in waits):.3f}", f"{st.median(ree):.3f}", f"{hidden:.0%}",
            f"{st.median(r['work_total_s'] for r in rs):.2f}", kinds, _rests(rs)]


def _rests(rs: list[dict]) -> str:
    """How soon after the push's end (s) the objects rested, median and 90th percentile, and
    how many actions they did not rest within t_rest; "–" where no repair began at rest."""
    rests = [t for r in rs for t in (r.get("decision_rest_s") or [None])[1:]]
    after = sorted(t - PlannerConfig.dt for t in rests if t is not None)
    if not after:
        return "–"
    p90 = after[min(len(after) - 1, int(0.9 * len(after)))]
    return f"{st.median(after):.3f}, {p90:.3f} ({sum(t is None for t in rests)} not)"


def main(argv: list[str]) -> int:
    """Entry point."""
    threads = None
    if argv[:1] == ["--threads"]:
        threads, argv = int(argv[1]), argv[2:]
    print(table(HEADER, [row(Path(d), threads) for d in argv]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
