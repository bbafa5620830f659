"""Push-changing's actions per episode under a perturbation that carries no information:
the same seeds and settings in `exact` (eval/) and with 0.3 mm of motion-capture noise
(perturb/, `perturb.sh`). If a seed's action count were the setting's, the two realities
would agree seed by seed; the spread between them is the episodes' own sensitivity,
against which the settings' difference is to be read.

Usage, from the repository root (prints markdown; perturb.txt holds its output):
  .venv/bin/python results/lookahead/rest/perturb.py"""

from __future__ import annotations

import statistics as st
from itertools import combinations
from math import comb
from pathlib import Path

import numpy as np

from tamp_planner.markdown import table
from tamp_planner.report import load_records

D = Path(__file__).parent
CELLS = {("before", "exact"): D / "eval/before/push-changing",
         ("final", "exact"): D / "eval/final/push-changing",
         ("before", "submm"): D / "perturb/before",
         ("final", "submm"): D / "perturb/final"}
LONG = 20  #: actions; an episode this long dithered (the tail)
BOOT = 10_000  #: bootstrap resamples of the paired seeds


def actions(directory: Path) -> dict[int, int]:
    """Seed -> actions of the cell's episodes."""
    return {r["seed"]: r["n_actions"] for r in load_records(directory)}


def sign_p(diffs: list[int]) -> float:
    """Two-sided sign test p of paired differences (ties dropped)."""
    up, down = sum(d > 0 for d in diffs), sum(d < 0 for d in diffs)
    n, k = up + down, min(up, down)
    return min(1.0, 2 * sum(comb(n, i) for i in range(k + 1)) / 2 ** n) if n else 1.0


def mean_ci(diffs: list[int]) -> tuple[float, float, float]:
    """Mean of diffs and its 95% bootstrap interval (seeded)."""
    x = np.array(diffs, dtype=float)
    rng = np.random.default_rng(0)
    means = x[rng.integers(0, len(x), (BOOT, len(x)))].mean(axis=1)
    return float(x.mean()), float(np.percentile(means, 2.5)), float(np.percentile(means, 97.5))


def main() -> None:
    cells = {k: actions(v) for k, v in CELLS.items()}
    seeds = sorted(set.intersection(*(set(c) for c in cells.values())))
    rows = []
    for (setting, reality), c in cells.items():
        n = [c[s] for s in seeds]
        rows.append((setting, reality, str(len(n)), f"{st.mean(n):.1f}", f"{st.median(n):g}",
                     str(sum(a >= LONG for a in n))))
    print(f"Actions per episode, push-changing, TAMPC at medium, seeds {seeds[0]}-{seeds[-1]}"
          f" ({len(seeds)} both ran):\n")
    print(table(("setting", "reality", "episodes", "mean", "median", f">= {LONG} actions"),
                rows))
    print("\nPaired by seed (second minus first):\n")
    rows = []
    for a, b in combinations(cells, 2):
        d = [cells[b][s] - cells[a][s] for s in seeds]
        m, lo, hi = mean_ci(d)
        rows.append((" ".join(a), " ".join(b), f"{m:+.1f} [{lo:+.1f}, {hi:+.1f}]",
                     f"{st.mean(abs(x) for x in d):.1f}", str(sum(abs(x) >= 5 for x in d)),
                     f"{sign_p(d):.2f}"))
    print(table(("first", "second", "mean difference [95% bootstrap]", "mean absolute difference",
                 "seeds apart by >= 5", "sign test p"), rows))
    d = [cells[("final", r)][s] - cells[("before", r)][s] for r in ("exact", "submm")
         for s in seeds]
    m, lo, hi = mean_ci(d)
    print(f"\nfinal minus before, both realities pooled ({len(d)} pairs): {m:+.1f} "
          f"[{lo:+.1f}, {hi:+.1f}] actions, sign test p = {sign_p(d):.2f}")


if __name__ == "__main__":
    main()
