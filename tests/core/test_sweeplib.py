"""results/sweeplib.sh: the study scripts' shared shell. A cell swept under a load log
carries its own samples, so that a kept cell's load.txt is not cut from the study's by hand.

The sweep itself is a stand-in script here (it appends one record per pass and sleeps), since
what is under test is the shell around `tamp sweep`, not the sweep."""

from __future__ import annotations

import subprocess
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

FAKE_SWEEP = """#!/bin/bash
# a stand-in for `tamp sweep ... --scenes N --out DIR`: one record per call, 1.2 s of work
while [ $# -gt 0 ]; do [ "$1" = --out ] && out=$2; shift; done
mkdir -p "$out"; sleep 1.2; echo '{}' >> "$out/results.jsonl"
"""

STUDY = """set -e
. "{lib}"
T=./fake-sweep
LOAD_EVERY=0.3 start_load_log study
cell_in_passes study/a 1 2 --x
cell study/b --x
sleep 0.8
"""


def _epochs(path: Path) -> list[int]:
    lines = path.read_text().splitlines()
    assert all(len(line.split()) == 3 for line in lines), lines
    return [int(line.split()[0]) for line in lines]


def test_a_cell_under_a_load_log_gets_its_own_samples_and_no_other_cells(tmp_path: Path) -> None:
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t"]
    subprocess.run([*git, "init", "-q"], cwd=tmp_path, check=True)
    subprocess.run([*git, "commit", "-q", "--allow-empty", "-m", "x"], cwd=tmp_path, check=True)
    sweep = tmp_path / "fake-sweep"
    sweep.write_text(FAKE_SWEEP)
    sweep.chmod(0o755)
    (tmp_path / "study").mkdir()
    script = STUDY.format(lib=ROOT / "results" / "sweeplib.sh")
    subprocess.run(["bash", "-c", script], cwd=tmp_path, check=True, timeout=60)

    study, a, b = tmp_path / "study", tmp_path / "study/a", tmp_path / "study/b"
    assert (a / "results.jsonl").read_text().count("{}") == 2  # two passes
    assert (a / "commit.txt").is_file() and (b / "commit.txt").is_file()  # kept
    whole = (study / "load.txt").read_text().splitlines()
    mine_a = (a / "load.txt").read_text().splitlines()
    mine_b = (b / "load.txt").read_text().splitlines()
    assert len(mine_a) >= 4 and len(mine_b) >= 2, (mine_a, mine_b)
    # each cell's samples are the study's own, a's all before b's, and the study
    # log goes on after the last cell is kept (the 0.8 s after it belong to no cell)
    assert not Counter(mine_a + mine_b) - Counter(whole)
    assert max(_epochs(a / "load.txt")) <= min(_epochs(b / "load.txt"))
    assert len(whole) > len(mine_a) + len(mine_b)
    assert not (study / ".load-cell").exists()
