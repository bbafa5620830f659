"""The calibration estimator's own spread, in two parts, each resumable (a rerun skips the
lines already there):

- `--sets N`: `tamp calibrate` on recordings of in-process push-high episodes whose
  execution world has a known b (the planner assumes medium), as tests/core/test_calibrate.py
  writes them, over N disjoint sets of 4 tuning seeds (0-3, 4-7, ...): the estimator's
  spread over scenes and noise draws. One line per (true b, seed set) in spread.jsonl.
- `--mc N`: `tamp calibrate --seed 0..N-1` on the recordings the test commits
  (tests/data/calibration): the Monte Carlo spread of one calibration of fixed recordings,
  which is all that moves between runs and machines. One line per (true b, seed) in
  mc.jsonl. The test's band comes from it.

    .venv/bin/python results/calibration/spread/spread.py [--sets 20] [--mc 20]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(REPO / "tests" / "core"))

import test_calibrate  # noqa: E402

from tamp_planner.cli import main as tamp  # noqa: E402

TRUE_B = (0.05, 0.1)


def _calibrate(runs: list[Path], tmp: str, *flags: str) -> dict:
    """`tamp calibrate --json` of runs: its exit status, b, ci95 and n_actions."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        code = tamp(["calibrate", *map(str, runs), "--out", str(Path(tmp) / "c.json"),
                     "--json", *flags])
    r = json.loads(out.getvalue().strip().splitlines()[-1]) if code == 0 else {}
    return {"exit": code, "b": r.get("b"), "ci95": r.get("ci95"),
            "n_actions": r.get("n_actions")}


def fixed(true_b: float, seed: int) -> dict:
    """b, ci95 and n_actions of calibrating the test's recordings with calibrate seed."""
    runs = sorted(test_calibrate.FIXTURES.glob(f"{test_calibrate._stem(true_b)}-*.mcap"))
    with tempfile.TemporaryDirectory() as tmp:
        return {"true_b": true_b, "calibrate_seed": seed,
                **_calibrate(runs, tmp, "--seed", str(seed))}


def _done(path: Path, key: str) -> set:
    if not path.exists():
        return set()
    return {(r["true_b"], json.dumps(r[key])) for r in map(json.loads, path.open())}


def one(true_b: float, seeds: list[int]) -> dict:
    """b, ci95 and n_actions of one calibration."""
    with tempfile.TemporaryDirectory() as tmp:
        runs = [Path(tmp) / f"push-high-{s}.mcap" for s in seeds]
        for path, seed in zip(runs, seeds, strict=True):
            test_calibrate._record(path, seed, true_b)
        return {"true_b": true_b, "seeds": seeds, **_calibrate(runs, tmp)}


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--sets", type=int, default=20)
    p.add_argument("--mc", type=int, default=20)
    args = p.parse_args()
    here = Path(__file__).parent
    done = _done(here / "spread.jsonl", "seeds")
    for k in range(args.sets):
        for true_b in TRUE_B:
            seeds = list(range(4 * k, 4 * k + 4))
            if (true_b, json.dumps(seeds)) not in done:
                with (here / "spread.jsonl").open("a") as f:
                    f.write(json.dumps(one(true_b, seeds)) + "\n")
    done = _done(here / "mc.jsonl", "calibrate_seed")
    for seed in range(args.mc):
        for true_b in TRUE_B:
            if (true_b, json.dumps(seed)) not in done:
                with (here / "mc.jsonl").open("a") as f:
                    f.write(json.dumps(fixed(true_b, seed)) + "\n")


if __name__ == "__main__":
    main()
