"""results/lookahead/summary.md from on/ and off/ (run from the repository root).

The "off" sweep ran two episodes at a time on one thread each, so its wall-clock waits are
inflated; its wait is also given as the steps it simulated at the throughput (physics
steps per second of planning work) the "on" sweep measured on the same task with both
cores: the wait the same work would have cost on the on-run's machine."""

from __future__ import annotations

from pathlib import Path

from tamp_planner.report import load_records
from tamp_planner.stats import wilson95 as wilson

HERE = Path(__file__).parent
TASKS = ("push-high", "push-changing", "push-L", "clutter")


def load(name: str) -> list[dict]:
    return load_records(HERE / name)


def main() -> None:
    on, off = load("on"), load("off")
    lines = ["| scenario | pipeline | success (95% CI) | total s | robot waits s | waiting | "
             "planning work s | steps/decision (median) | repairs |", "|" + "---|" * 9]
    for task in TASKS:
        a = [r for r in on if r["scenario"] == task]
        rate = (sum(sum(r["decision_steps"]) for r in a)
                / sum(r["planning_compute_s"] for r in a))  # steps/s, both cores
        for name, rs in (("on", a), ("off", [r for r in off if r["scenario"] == task])):
            n, k = len(rs), sum(r["success"] for r in rs)
            lo, hi = wilson(k, n)
            wait = sum(r["planning_time_s"] for r in rs) / n
            exe = sum(r["execution_time_s"] for r in rs) / n
            steps = sorted(s for r in rs for s in r["decision_steps"])
            reps: dict[str, int] = {}
            for r in rs:
                for kind in r["repairs"]:
                    reps[kind] = reps.get(kind, 0) + 1
            if name == "off":
                implied = sum(sum(r["decision_steps"]) for r in rs) / n / rate
                waits = f"{wait:.2f} (at the on-run's {rate:,.0f} steps/s: {implied:.2f})"
                frac = f"{100 * implied / (implied + exe):.0f}%"
                work = f"{wait:.2f}"
            else:
                waits, frac = f"{wait:.2f}", f"{100 * wait / (wait + exe):.0f}%"
                work = f"{sum(r['planning_compute_s'] for r in rs) / n:.2f}"
            lines.append(
                f"| {task} | {name} | {k}/{n} [{100 * lo:.0f}, {100 * hi:.0f}]% | "
                f"{(wait + exe):.1f} | {waits} | {frac} | {work} | "
                f"{steps[len(steps) // 2]:,} | "
                f"{', '.join(f'{v} {k}' for k, v in sorted(reps.items()))} |")
    commit = (HERE / "on" / "commit.txt").read_text().strip()[:7]
    text = (f"# Deciding during the previous action: TAMPC at medium, evaluation seeds "
            f"100000-100029 (commit {commit})\n\n" + "\n".join(lines) + "\n")
    (HERE / "summary.md").write_text(text)
    print(text)


if __name__ == "__main__":
    main()
