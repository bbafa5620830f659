"""Summarise a batch (`bringup.py --episodes N --json`): per-episode outcome and recording,
and the memory, threads and open files of the long-lived processes over the batch.

    python bringup_scripts/soak_report.py BATCH.jsonl --out DIR

BATCH.jsonl holds bringup's output (its JSON lines are picked out). Writes DIR/summary.md
(a table and the growth after warm-up) and DIR/processes.png (the curves). Growth is
measured from the end of the warm-up (the first --warmup episodes, default 5) to the end.
Exit 0, or 1 when an episode is missing from the recordings or a curve grew by more than
--max-growth (default 10%).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from tamp_planner.episode import legacy


def episodes(path: Path) -> list[dict]:
    """The JSON records among bringup's output lines."""
    out = []
    for line in path.read_text().splitlines():
        if line.startswith("{"):
            try:
                out.append(legacy(json.loads(line)))
            except json.JSONDecodeError:
                continue
    return out


def growth(values: list[float], warmup: int) -> float:
    """Relative growth from the end of the warm-up to the last episode."""
    base = values[min(warmup, len(values) - 1)]
    return (values[-1] - base) / base if base else 0.0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("batch", type=Path)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--warmup", type=int, default=5)
    ap.add_argument("--max-growth", type=float, default=0.10)
    args = ap.parse_args(argv)
    runs = episodes(args.batch)
    if not runs or "processes" not in runs[0]:
        print(f"soak_report: no batch records in {args.batch}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    series = {f"{proc} {key}": [r["processes"][proc].get(key, 0) for r in runs]
              for proc in ("execution", "bringup") for key in ("rss_mb", "threads", "fds")}
    grown = {name: growth(vals, args.warmup) for name, vals in series.items()}
    holes = [r["seed"] for r in runs if r["recording"]]
    lines = [f"# Batch of {len(runs)} episodes ({runs[0]['scenario']}, {runs[0]['planner']}, "
             f"seeds {runs[0]['seed']}-{runs[-1]['seed']})", "",
             f"- success: {sum(r['success'] for r in runs)} of {len(runs)}",
             f"- recordings with a hole: {len(holes)} {holes or ''}",
             f"- execution node: one process throughout: "
             f"{len({r['processes']['execution'].get('pid') for r in runs}) == 1}", "",
             f"| curve | after warm-up (episode {args.warmup + 1}) | last | growth |",
             "|---|---|---|---|"]
    for name, vals in series.items():
        base = vals[min(args.warmup, len(vals) - 1)]
        lines.append(f"| {name} | {base} | {vals[-1]} | {100 * grown[name]:+.1f}% |")
    lines += ["", "| episode | seed | success | actions | total s | wall s | recording | "
              "execution MB | threads |", "|---|---|---|---|---|---|---|---|---|"]
    for k, r in enumerate(runs):
        p = r["processes"]["execution"]
        lines.append(f"| {k + 1} | {r['seed']} | {r['success']} | {r['n_actions']} | "
                     f"{r['total_time_s']:.2f} | {r['wall_time_s']} | "
                     f"{'; '.join(r['recording']) or 'whole'} | {p.get('rss_mb')} | "
                     f"{p.get('threads')} |")
    (args.out / "summary.md").write_text("\n".join(lines) + "\n")
    _plot(series, args.out / "processes.png")
    print("\n".join(lines[:12 + len(series)]))
    return 1 if holes or max(grown.values()) > args.max_growth else 0


def _plot(series: dict[str, list[float]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(12, 3.2))
    for ax, key, unit in zip(axes, ("rss_mb", "threads", "fds"), ("MB", "threads", "files"),
                             strict=True):
        for name, vals in series.items():
            if name.endswith(key):
                ax.plot(range(1, len(vals) + 1), vals, marker=".", label=name.split()[0])
        ax.set_xlabel("episode")
        ax.set_ylabel(unit)
        ax.set_ylim(bottom=0)
        ax.legend()
    fig.suptitle("Long-lived processes over the batch (after each episode)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
