"""`tamp sweep`: results per episode, resumable, summary statistics."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tamp_planner import records, study
from tamp_planner.cli import main


def test_sweep_writes_results_and_resumes_without_repeating(tmp_path, capsys) -> None:
    args = ["sweep", "--scenarios", "push-low", "--planners", "tampc", "--levels", "none",
            "--scenes", "2", "--out", str(tmp_path)]
    assert main(args) == 0
    table = capsys.readouterr().out
    assert "| push-low | none (0) | tampc | exact | 2 | 100% |" in table
    lines = (tmp_path / "results.jsonl").read_text().splitlines()
    assert len(lines) == 2
    record = json.loads(lines[0])
    assert {"scene_seed", "config_hash", "level", "action_speeds", "success"} <= set(record)
    # a torn last line (killed mid-write) is ignored, and a rerun adds nothing
    with (tmp_path / "results.jsonl").open("a") as f:
        f.write('{"task": "push-lo')
    assert main(args) == 0
    assert len(records.load_results(tmp_path / "results.jsonl")) == 2
    assert (tmp_path / "summary.csv").read_text().startswith("scenario,planner,level")
    for name in ("success_rate.png", "total_time.png"):
        assert (tmp_path / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plot_redraws_from_results_and_rejects_an_empty_dir(tmp_path, capsys) -> None:
    assert main(["sweep", "--scenarios", "push-low", "--planners", "tampc", "--levels", "none",
                 "--scenes", "1", "--out", str(tmp_path)]) == 0
    (tmp_path / "total_time.png").unlink()
    capsys.readouterr()
    assert main(["plot", str(tmp_path)]) == 0
    assert "total_time.png" in capsys.readouterr().out
    assert (tmp_path / "total_time.png").exists()
    assert main(["plot", str(tmp_path / "nothing")]) == 2


def test_summary_statistics() -> None:
    records = [{"scenario": "t", "planner": "p", "level": "low", "uncertainty_b": 0.05,
                "success": s, "total_time_s": t, "n_actions": 2, "action_speeds": [0.1, 0.3],
                "planning_time_s": 1.0, "execution_time_s": t - 1.0}
               for s, t in ((True, 2.0), (False, 4.0), (True, 6.0))]
    (row,) = study.summarize(records)
    assert row["episodes"] == 3 and row["success_rate"] == pytest.approx(2 / 3)
    assert row["mean_total_time_s"] == pytest.approx(4.0)
    assert row["total_time_ci95_s"] == pytest.approx(1.96 * np.std([2, 4, 6], ddof=1) / 3**0.5)
    assert row["mean_action_speed"] == pytest.approx(0.2)


def test_config_hash_changes_with_any_setting() -> None:
    from tamp_planner.config import PlannerConfig

    assert study.config_hash(PlannerConfig()) == study.config_hash(PlannerConfig())
    assert study.config_hash(PlannerConfig(k_samples=9)) != study.config_hash(PlannerConfig())


def test_bad_sweep_flags_exit_2(capsys) -> None:
    with pytest.raises(SystemExit) as err:
        main(["sweep", "--scenarios", "push-nowhere", "--out", "x"])
    assert err.value.code == 2
    with pytest.raises(SystemExit) as err:
        main(["sweep", "--levels", "medium,extreme", "--out", "x"])
    assert err.value.code == 2


def test_adaptivity_compares_the_first_and_last_third_of_the_actions() -> None:
    assert study.thirds([0.3, 0.3, 0.2, 0.1, 0.05, 0.05]) == pytest.approx((0.3, 0.05))
    assert study.thirds([0.4, 0.1, 0.1, 0.1]) == pytest.approx((0.25, 0.1))  # thirds round up
    rec = {"scenario": "clutter", "planner": "tampc", "level": "medium", "uncertainty_b": 0.075,
           "success": True, "total_time_s": 9.0, "n_actions": 3, "planning_time_s": 5.0,
           "execution_time_s": 4.0}
    rows = study.summarize([{**rec, "action_speeds": [0.2, 0.1, 0.05]},
                            {**rec, "action_speeds": [0.4, 0.2, 0.15]},
                            {**rec, "action_speeds": [0.5], "n_actions": 1}])  # too short
    assert rows[0]["speed_first_third"] == pytest.approx(0.3)
    assert rows[0]["speed_last_third"] == pytest.approx(0.1)
    assert "| 0.30 / 0.10 |" in study.markdown_table(rows)
    short = study.summarize([{**rec, "action_speeds": [0.5], "n_actions": 1}])
    assert math.isnan(short[0]["speed_first_third"]) and "| – |" in study.markdown_table(short)
