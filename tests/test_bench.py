"""`tamp bench`: the figures exist, are consistent, and the JSON has the documented keys."""

from __future__ import annotations

import json

import pytest

from tamp_planner import bench
from tamp_planner.cli import main

KEYS = {"decision_median_s", "decision_p95_s", "steps", "steps_per_s",
        "bare_rollout_steps_per_s", "serial_steps_per_s", "efficiency", "speedup_vs_serial",
        "thread_scaling", "peak_rss_mb"}


def test_bench_json_has_every_figure(capsys) -> None:
    assert main(["bench", "--repeats", "1", "--workloads", "tampc/push-low/first", "--json"]) == 0
    result = json.loads(capsys.readouterr().out.strip())
    figures = result["workloads"]["tampc/push-low/first"]
    assert KEYS <= set(figures)
    assert figures["steps"] > 0 and figures["decision_median_s"] > 0
    # the bare replay of the same calls cannot be much slower than the decision itself
    assert 0.0 < figures["efficiency"] < 1.5
    assert figures["steps_per_s"] == pytest.approx(
        figures["efficiency"] * figures["bare_rollout_steps_per_s"])


def test_unknown_workload_is_rejected(capsys) -> None:
    assert main(["bench", "--workloads", "rrt/push-low/first"]) == 2
    assert "unknown workload" in capsys.readouterr().err


def test_workload_names_follow_the_documented_pattern() -> None:
    names = [w.name for w in bench.WORKLOADS]
    assert "tampc/push-low/first" in names and "tampc/push-low/warm" in names
    assert any(n.startswith("mpc/") for n in names) and any(n.startswith("uampc/") for n in names)
