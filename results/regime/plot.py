"""The regime map of issue 28, section 1: success against b, one line per planner and
variant, from the cells of results/regime (`run.sh`). Prints the table (markdown) and
writes regime.png beside it.

    .venv/bin/python results/regime/plot.py [DIR]      # DIR: results/regime by default

A variant is a cell's directory below DIR (tau/0.05-beyond, mpc/no-ceiling, ...); cells
of one tau are drawn as one line per planner (tau/0.05, tau/0.05-beyond and
tau/0.05-further together).
The model's own tau up to high (b <= 0.1) is the final study's (results/study-final/
defaults, push-high), on the map's seeds (100000-100099): the line tau/0.05 joins it.
Partial cells (results.jsonl.gz without commit.txt, or a results.jsonl being written)
count as far as they go, and the table says how many episodes each point holds.
"""

from __future__ import annotations

import sys
from collections import defaultdict
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from tamp_planner.report import ReportError, load_records  # noqa: E402
from tamp_planner.stats import percent, wilson95  # noqa: E402


def _records(cell: Path) -> list[dict]:
    """A cell's records: its results.jsonl where one is being written, else its gz."""
    try:
        return load_records(cell, prefer_live=True)
    except ReportError:
        return []


def _variant(cell: Path, root: Path) -> str:
    """The line a cell's records belong to: its path below root, tau/T-beyond (or any
    tau/T-SUFFIX) as tau/T."""
    name = str(cell.relative_to(root))
    return name.split("-")[0] if name.startswith("tau/") else name


STUDY = Path("results/study-final/defaults")  # tau 0.05 at b <= 0.1
SEEDS = range(100000, 100100)  # the map's scenes


def points(root: Path, scenario: str = "push-high", study: Path | None = STUDY
           ) -> dict[tuple[str, str], dict[float, list[bool]]]:
    """(variant, planner) -> b -> the successes of its episodes on `scenario` (the map's
    seeds), with `study`'s cells as the variant tau/0.05 where it exists."""
    out: dict[tuple[str, str], dict[float, list[bool]]] = defaultdict(lambda: defaultdict(list))
    cells = [(p.parent, _variant(p.parent, root)) for p in root.rglob("results.jsonl*")]
    if study is not None and study.exists():
        cells.append((study, "tau/0.05"))
    for cell, variant in sorted(set(cells)):
        for r in _records(cell):
            if r["scenario"] != scenario or r["seed"] not in SEEDS:
                continue
            out[(variant, r["planner"])][float(r["uncertainty_b"])].append(bool(r["success"]))
    return out


def table(data: dict[tuple[str, str], dict[float, list[bool]]]) -> str:
    """Success (%) with its 95% Wilson interval and episodes, per line and b."""
    bs = sorted({b for line in data.values() for b in line})
    rows = ["| variant | planner | " + " | ".join(f"b = {b:g}" for b in bs) + " |",
            "|---|---|" + "---|" * len(bs)]
    for (variant, planner), line in sorted(data.items()):
        cells = []
        for b in bs:
            s = line.get(b, [])
            if not s:
                cells.append("–")
                continue
            lo, hi = wilson95(sum(s), len(s))
            cells.append(f"{percent(sum(s), len(s))} [{100 * lo:.0f}, {100 * hi:.0f}] ({len(s)})")
        rows.append(f"| {variant} | {planner} | " + " | ".join(cells) + " |")
    return "\n".join(rows)


def _panel(variant: str) -> str:
    """The panel a line is drawn in: its tau (the MPC variants run at the model's, 0.05)."""
    return variant if variant.startswith("tau/") else "tau/0.05"


def plot(data: dict[tuple[str, str], dict[float, list[bool]]], out: Path) -> None:
    """Success against b with 95% intervals: a panel per tau, a line per planner, and the
    MPC variants (one of the fair MPC's additions removed) dashed in the model's panel."""
    panels = sorted({_panel(v) for v, _ in data}, key=lambda t: float(t.split("/")[1]))
    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 4.5), sharey=True,
                             squeeze=False)
    for ax, panel in zip(axes[0], panels, strict=True):
        lines = sorted(item for item in data.items() if _panel(item[0][0]) == panel)
        for i, ((variant, planner), line) in enumerate(lines):
            bs = sorted(line)
            shift = 0.0015 * (i - (len(lines) - 1) / 2)  # lines that coincide stay apart
            rate = [sum(line[b]) / len(line[b]) for b in bs]
            lo, hi = zip(*(wilson95(sum(line[b]), len(line[b])) for b in bs), strict=True)
            ax.errorbar([b + shift for b in bs], [100 * r for r in rate],
                        yerr=[[max(0.0, 100 * (r - a)) for r, a in zip(rate, lo, strict=True)],
                              [max(0.0, 100 * (c - r)) for r, c in zip(rate, hi, strict=True)]],
                        marker="o", capsize=3, linestyle="-" if variant == panel else "--",
                        label=planner if variant == panel else f"{planner}, {variant}")
        ax.set_title(f"\u03c4 = {panel.split('/')[1]} s" + (" (the model's)"
                     if panel == "tau/0.05" else ""))
        ax.set_xlabel("b (lines shifted apart)")
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("push-high success (%), 95% interval")
    fig.suptitle("push-high: where does an uncertainty-blind planner fail?")
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)


def main(argv: list[str]) -> int:
    root = Path(argv[0]) if argv else Path("results/regime")
    data = points(root)
    if not data:
        print(f"no records under {root}", file=sys.stderr)
        return 1
    print(table(data))
    plot(data, root / "regime.png")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
