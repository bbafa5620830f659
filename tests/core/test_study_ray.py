"""`tamp sweep --ray`: the same results file from Ray tasks on a local Ray instance."""

from __future__ import annotations

import json
import sys

import pytest

from tamp_planner import records
from tamp_planner.cli import main

# push-high at low noise: four actions per episode, so the snapshots have middle frames
SWEEP = ["sweep", "--scenarios", "push-high", "--planners", "tampc", "--levels", "low",
         "--scenes", "2", "--first-seed", "0", "--snapshots", "1"]
# times differ, and so does config_hash: it covers nthread (cores here, --ray-cpus on Ray)
SAME = ("scenario", "planner", "level", "scene_seed", "uncertainty_b", "success", "failure",
        "n_actions", "action_speeds", "final_goal_distance_m")


def _by_key(path) -> dict:
    return {records.key(r): r for r in records.load_results(path)}


def test_ray_backend_writes_the_same_records_and_resumes(tmp_path, capsys) -> None:
    local, ray_dir = tmp_path / "local", tmp_path / "ray"
    assert main([*SWEEP, "--out", str(local)]) == 0
    assert main([*SWEEP, "--out", str(ray_dir), "--ray", "local"]) == 0
    a, b = _by_key(local / "results.jsonl"), _by_key(ray_dir / "results.jsonl")
    assert set(a) == set(b) and len(b) == 2
    for key, record in a.items():
        assert set(b[key]) == set(record)
        assert {f: b[key][f] for f in SAME} == {f: record[f] for f in SAME}, key
    assert "| push-high | low (0.05) | tampc | exact | 2 |" in capsys.readouterr().out
    # snapshots of the first seed only, as the local backend writes them
    for out in (local, ray_dir):
        (shot,) = (out / "snapshots").iterdir()
        assert shot.name == "push-high-tampc-low-0"
        assert {"initial.png", "final.png", "strip.png"} <= {p.name for p in shot.iterdir()}
    # a rerun adds nothing (and needs no Ray start: nothing is left to run)
    lines = (ray_dir / "results.jsonl").read_text()
    assert main([*SWEEP, "--out", str(ray_dir), "--ray", "local"]) == 0
    assert (ray_dir / "results.jsonl").read_text() == lines
    assert [json.loads(line)["scene_seed"] for line in lines.splitlines()].count(0) == 1


@pytest.mark.parametrize("address", ["auto", "127.0.0.1:1", "no-port"])
def test_an_unreachable_ray_address_is_one_line_and_exit_2(tmp_path, capsys, monkeypatch,
                                                           address) -> None:
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    if address == "auto":  # not another test run's local Ray, found by a process scan
        import ray._private.services

        def nothing() -> list:
            return []

        nothing.cache_clear = lambda: None  # ray clears its lru_cache on shutdown
        monkeypatch.setattr(ray._private.services, "find_gcs_addresses", nothing)
    assert main([*SWEEP, "--out", str(tmp_path), "--ray", address]) == 2
    err = capsys.readouterr().err
    assert err.rstrip().splitlines()[-1].split("\r")[-1].startswith("tamp: error: ")
    assert not records.load_results(tmp_path / "results.jsonl")


def test_ray_and_workers_together_exit_2(tmp_path, capsys) -> None:
    assert main([*SWEEP, "--out", str(tmp_path), "--ray", "local", "--workers", "2"]) == 2
    assert "--workers" in capsys.readouterr().err


def test_without_ray_the_reason_names_the_extra(tmp_path, capsys, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray -> ImportError
    assert main([*SWEEP, "--out", str(tmp_path), "--ray", "local"]) == 2
    assert "pip install tamp_planner[ray]" in capsys.readouterr().err
