"""`tamp sweep --snapshots K` on the local process pool: the first K seeds of each cell."""

from __future__ import annotations

from PIL import Image

from tamp_planner import records, study
from tamp_planner.cli import main
from tamp_planner.render import WIDTH


def test_pool_sweep_renders_the_first_seeds_of_each_cell(tmp_path) -> None:
    args = ["sweep", "--scenarios", "push-low", "--planners", "tampc", "--levels", "none,low",
            "--scenes", "3", "--first-seed", "4", "--snapshots", "2", "--workers", "2",
            "--out", str(tmp_path)]
    assert main(args) == 0
    shots = sorted(p.name for p in (tmp_path / "snapshots").iterdir())
    assert shots == [f"push-low-tampc-{lv}-{s}" for lv in ("low", "none") for s in (4, 5)]
    by_key = {records.key(r): r for r in records.load_results(tmp_path / "results.jsonl")}
    for name in shots:
        record = by_key[("push-low", "tampc", name.split("-")[3], int(name.split("-")[4]),
                          "exact")]
        frames = sorted((tmp_path / "snapshots" / name).glob("*.png"))
        assert {"initial.png", "final.png", "strip.png"} <= {p.name for p in frames}
        # initial, one per middle third that exists, final: as `tamp episode --render`
        strip = Image.open(tmp_path / "snapshots" / name / "strip.png")
        assert strip.size[0] == WIDTH * (len(frames) - 1)
        assert record["n_actions"] >= 1


def test_snapshot_keys_are_the_lowest_seeds_per_cell() -> None:
    jobs = study.grid(["push-low"], ["tampc", "mpc"], ["none"], 4, first_seed=10)
    keys = study.snapshot_keys(jobs, 2)
    assert keys == {("push-low", p, "none", s, "exact") for p in ("tampc", "mpc") for s in (10, 11)}
    assert study.snapshot_keys(jobs, 0) == set()
