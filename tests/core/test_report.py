"""`tamp report`: a kept study's tables come from its files, and the docs paste them."""

from __future__ import annotations

import gzip
import json
import re
from pathlib import Path

import pytest

from tamp_planner.cli import main
from tamp_planner.report import (
    ReportError,
    adaptivity_report,
    implied_wait,
    load_records,
    rate_for,
    report,
)
from tamp_planner.stats import percent

ROOT = Path(__file__).resolve().parents[2]


def _record(seed: int, success: bool, total: float, **kw: object) -> dict:
    r = {"scenario": "push-high", "planner": "tampc", "level": "medium", "uncertainty_b": 0.075,
         "seed": seed, "seeds": "evaluation", "success": success, "n_actions": 2,
         "action_speeds": [0.2, 0.1], "total_time_s": total, "planning_time_s": 0.5,
         "execution_time_s": total - 0.5, "decision_times_s": [0.4, 0.1],
         "decision_compute_s": [0.4, 0.8], "decision_steps": [40_000, 80_000]}
    r.update(kw)
    return r


def _write(d: Path, records: list[dict], gz: bool = True) -> None:
    d.mkdir(parents=True, exist_ok=True)
    text = "".join(json.dumps(r) + "\n" for r in records)
    if gz:
        (d / "results.jsonl.gz").write_bytes(gzip.compress(text.encode()))
    else:
        (d / "results.jsonl").write_text(text)


def test_a_wait_is_scaled_by_the_work_it_did_at_the_bench_rate() -> None:
    # decision 1 waited all of its 0.4 s compute, decision 2 waited 0.1 of 0.8 s; at
    # 200,000 steps/s their work takes 0.2 and 0.4 s, so the waits are 0.2 and 0.05 s
    assert implied_wait(_record(1, True, 3.0), 200_000.0) == pytest.approx(0.25)
    rates = {"tampc/push-high/first": 1.0, "mpc/push-high/first": 2.0}
    assert rate_for(rates, "mpc", "push-low") == 2.0  # the planner's own, on push-high
    assert rate_for(rates, "uampc", "push-high") == 1.0  # TAMPC's, on the task
    assert rate_for(rates, "uampc", "clutter") is None
    rates["tampc/clutter/first"] = 0.1  # clutter's steps, not UAMPC's push-high batching
    rates["uampc/push-high/first"] = 1.5
    assert rate_for(rates, "uampc", "clutter") == 0.1
    assert rate_for(rates, "uampc", "push-L") == 1.5


def test_the_report_counts_successes_with_their_interval_and_names_the_commit(
        tmp_path: Path) -> None:
    d = tmp_path / "study"
    _write(d, [_record(100000 + i, i < 9, 3.0 + i, work_total_s=2.0 + i) for i in range(10)])
    (d / "commit.txt").write_text("0123456789abcdef\n")
    samples = [(1000, 2.1, 99), (1030, 1.9, 97), (1060, 2.0, 98), (1090, 2.0, 98),
               (9000, 2.1, 99), (9030, 1.9, 97), (9060, 2.0, 98)]  # resumed after a gap
    (d / "load.txt").write_text("".join(f"{t} {a:.2f} {b}\n" for t, a, b in samples))
    paired = {"steps": [200_000.0], "one_thread_s": [1.0]}
    (d / "bench.json").write_text(json.dumps({
        "machine": {"cpus": 2}, "workloads": {"tampc/push-high/first": {"paired": paired}}}))
    text = report(d)
    assert "10 episodes, evaluation seeds 100000-100009, commit 0123456" in text
    assert "load average 2.0 (max 2.1) on 2 cores" in text and "busy 98%" in text
    assert "(3 min sampled)" in text  # 7 samples 30 s apart; the gap between parts not
    row = next(line for line in text.splitlines() if line.startswith("| push-high"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[4] == "90% [60, 98]"  # 9 of 10, Wilson
    assert (percent(199, 200), percent(194, 200), percent(26, 30)) == ("99.5%", "97%", "86.7%")
    assert cells[6] == "7.5 ± 1.9"  # mean 3..12 s, normal 95% interval
    assert cells[8] == "0.25"  # every episode's waits at the bench's 200,000 steps/s
    assert cells[9] == "6.5"  # the work clock's totals, 2..11 s
    assert cells[10] == "60,000"
    assert main(["report", str(d), "--plot"]) == 0
    assert (d / "success_rate.png").stat().st_size > 0 and (d / "total_time.png").exists()
    (d / "commit.txt").unlink()  # a sweep still going: its first line says so
    assert "100000-100009, a partial sweep (no commit.txt yet); machine load" in report(d)


def test_a_directory_of_settings_is_a_sensitivity_table(tmp_path: Path) -> None:
    d = tmp_path / "sensitivity"
    _write(d / "default", [_record(100000, True, 4.0), _record(100001, True, 6.0)])
    _write(d / "Q_5", [_record(100000, False, 9.0, settings={"q_samples": 5})], gz=False)
    assert report(d).splitlines()[4].startswith("| Q_5 ")  # by name, without the study's order
    (d / "order.txt").write_text("default\nQ_5\n")
    text = report(d)
    lines = text.splitlines()
    assert lines[0].startswith("2 settings, TAMPC at medium")  # what its records hold
    assert lines[4].startswith("| default | 2/2 ") and "| 5.0 ± 2.0 |" in lines[4]
    assert lines[5].startswith("| Q_5 (`q_samples=5`) | 0/1 [0, 79]% | 9.0 ± 0.0 |")
    assert main(["report", str(d), "--plot"]) == 0
    assert (d / "sensitivity.png").stat().st_size > 0


def test_an_empty_directory_is_a_clear_error(tmp_path: Path, capsys) -> None:
    with pytest.raises(ReportError, match="no results"):
        report(tmp_path)
    assert main(["report", str(tmp_path / "missing")]) == 2
    assert "not a directory" in capsys.readouterr().err


def test_a_resumed_sweep_reads_as_committed_or_as_it_goes(tmp_path: Path) -> None:
    """The committed gz comes first (the docs' tables), the live results.jsonl a resumed
    sweep appends to with prefer_live (the regime plot of a cell still running)."""
    _write(tmp_path, [_record(1, True, 5.0)])
    _write(tmp_path, [_record(1, True, 5.0), _record(2, False, 7.0)], gz=False)
    assert [r["seed"] for r in load_records(tmp_path)] == [1]
    assert [r["seed"] for r in load_records(tmp_path, prefer_live=True)] == [1, 2]
    (tmp_path / "results.jsonl.gz").unlink()
    assert [r["seed"] for r in load_records(tmp_path)] == [1, 2]
    (tmp_path / "results.jsonl").unlink()
    with pytest.raises(ReportError, match="no results"):
        load_records(tmp_path, prefer_live=True)


def test_the_docs_tables_are_the_report_of_the_committed_results() -> None:
    """Every `tamp report` block of the README and of docs/ equals the report of its files
    (`--adaptivity`: the adaptivity section `tamp report` prints after the tables)."""
    seen = set()
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        blocks = re.findall(r"<!-- tamp report (\S+)((?: --level \S+)?)((?: --adaptivity)?) -->"
                            r"\n(.*?)<!-- end report -->", page.read_text(), re.S)
        for name, options, section, block in blocks:
            level = options.split()[-1] if options else None
            text = (adaptivity_report(ROOT / name, level=level) if section
                    else report(ROOT / name, level=level))
            assert block.strip() == text.strip(), (
                f"{page.name}'s {name}{options}{section} is stale")
            seen.add((page.name, name + section))
    assert ("README.md", "results/study-final/defaults") in seen
    assert ("results.md", "results/study-final/defaults") in seen
    assert ("results.md", "results/adaptivity/demo --adaptivity") in seen


def test_one_table_builder_and_the_intervals() -> None:
    from tamp_planner import markdown
    from tamp_planner.stats import ci95, wilson95

    assert markdown.table(["a", "b"], [["1", "2"]]) == "| a | b |\n|---|---|\n| 1 | 2 |"
    with pytest.raises(ValueError, match="1 cells under 2 columns"):
        markdown.table(["a", "b"], [["1"]])
    lo, hi = wilson95(200, 200)  # all succeeded: the interval still reaches below 100%
    assert hi == 1.0 and 0.98 < lo < 0.99 and wilson95(0, 0) == (0.0, 0.0)
    assert ci95([1.0]) == 0.0 and ci95([1.0, 3.0]) == pytest.approx(1.96 * 2 ** 0.5 / 2 ** 0.5)
