"""`tamp calibrate`: b recovered from recordings of a cell whose true b is known, the
same from a recording of a bridge faster than real time, and bad input refused in one line.

The recordings are written as the recorder writes them (tests/core/test_snapshots_mcap.py's
Log, plus /tamp/cmd_vel), from in-process episodes whose execution world has the true b
while the planner assumes medium: the poses every physics step, a plan per decision, the
commands at 50 Hz while an action runs, the final status. Those of the known-b test are
committed (tests/data/calibration, written by `python tests/core/test_calibrate.py`): an
episode simulated here would differ from machine to machine (MuJoCo's contacts are
chaotic at the last bit), and so would its b.
"""

from __future__ import annotations

import dataclasses
import functools
import json
from pathlib import Path

import numpy as np
import pytest
from test_snapshots_mcap import T0, TYPES, Log, S, _header

from tamp_bringup import mcap_profile
from tamp_planner.cli import main
from tamp_planner.episode import run_episode
from tamp_planner.reality import Reality
from tamp_planner.scenarios import make_scene
from tamp_planner.world import World

SEEDS = (0, 1, 2, 3)  #: tuning seeds
TRUE_B = (0.05, 0.1)
#: the committed recordings of in-process episodes on SEEDS at each TRUE_B (`write_fixtures`)
FIXTURES = Path(__file__).resolve().parents[1] / "data" / "calibration"
#: true b -> the band of b that `tamp calibrate --seed 0..19` gives on FIXTURES (0.0672 to
#: 0.0867, and 0.1105 to 0.1298: results/calibration/spread/mc.jsonl), widened by half its
#: width each side for another machine's rounding. Measured with the model's scatter about
#: its samples' mean; about the deterministic prediction (today's), seed 0 gives 0.061 and
#: 0.111, inside it, and the bias bounds below hold it as they held the earlier reading
BAND = {0.05: (0.0575, 0.0964), 0.1: (0.1009, 0.1394)}
#: the band must lie within these multiples of the truth. The estimator reads high: over 20
#: sets of 4 tuning seeds its median is 1.33x a true 0.05 and 1.20x a true 0.1, and its 95%
#: interval holds the truth 13 and 14 times in 20 (results/calibration/spread/spread.jsonl;
#: the bias is the issue "TAMPC that keeps the object"'s)
BIAS_BOUND = (0.6, 2.0)
CLOCK = "rosgraph_msgs/msg/Clock"


@functools.lru_cache(maxsize=8)
def _episode(seed: int, true_b: float) -> tuple:
    """An in-process push-high episode whose execution world has b = true_b (the planner
    assumes medium): scene, result, the execution world's states every step, and (sim time
    s, decision) of each decision."""
    scene = make_scene("push-high", seed)
    steps: list[np.ndarray] = []
    decisions: list = []
    result = run_episode(scene, "tampc", 0.075, seed, reality=Reality("true", b=true_b),
                         on_step=steps.append,
                         on_action=lambda i, d, s: decisions.append((steps[-1][0], d)))
    return scene, result, steps, decisions


def _record(path: Path, seed: int, true_b: float, rate: float = 1.0,
            compress: bool = False, jitter_s: float = 0.0, stamp_offset_s: float = 0.0) -> None:
    """The recording of `_episode(seed, true_b)`. rate: the sim bridge ran this many times
    faster than real time, so the log times are wall time and the stamps and /clock (every
    40 ms of sim time) are sim time. jitter_s: each pose arrived up to this much later than
    its capture (uniform; its log time, not its stamp). stamp_offset_s: the poses' stamps
    are on a clock this far ahead (a driver stamping with its own clock)."""
    late = np.random.default_rng(7)
    scene, result, steps, decisions = _episode(seed, true_b)
    world = World(scene)
    TYPES["twist"] = "geometry_msgs/msg/TwistStamped"
    log = Log(path, world, compress)
    log.schemas["twist"] = log.writer.register_msgdef(
        TYPES["twist"], mcap_profile.message_definition(TYPES["twist"]))
    clock = log.writer.register_msgdef(CLOCK, mcap_profile.message_definition(CLOCK))
    wall = T0 + 7 * S  # (another origin than the sim clock's)
    ns = lambda t: T0 + round(t * S) if rate == 1.0 else wall + round(t * S / rate)  # noqa: E731
    sim = lambda t: T0 + round(t * S)  # noqa: E731
    start = world.get_state()
    for k in range(3):
        log.state(ns(-0.08 + 0.04 * k), start, stamp=sim(-0.08 + 0.04 * k))
    starts = [0.0] + [t for t, _ in decisions[:-1]]  # sim time each decision was made
    for state in steps:
        log.state(ns(state[0] + jitter_s * late.random()), state,
                  stamp=sim(state[0] + stamp_offset_s))
        if rate != 1.0 and round(state[0] / 0.005) % 8 == 0:
            log.writer.write_message("/clock", clock, {"clock": _header(sim(state[0]))[
                "stamp"]}, log_time=ns(state[0]))
    ends = [t for t, _ in decisions]
    for t0, t1, (_, decision) in zip(starts, ends, decisions, strict=True):
        log.plan(ns(t0))
        for j in range(int((t1 - t0) / 0.02)):  # 50 Hz: the action for dt = 0.5 s, then 0
            t = t0 + 0.02 * j
            vx, vy, wz = (float(v) for v in decision.action[:3]) if j < 25 else (0.0,) * 3
            log.writer.write_message("/tamp/cmd_vel", log.schemas["twist"], {
                "header": _header(sim(t)), "twist": {"linear": {"x": vx, "y": vy, "z": 0.0},
                                                     "angular": {"x": 0.0, "y": 0.0, "z": wz}}},
                log_time=ns(t))
    log.status(ns(steps[-1][0] + 0.01), "success" if result.success else "failed")
    log.close()
    path.with_suffix(".scene.yaml").write_text(scene.to_yaml())


def _stem(true_b: float) -> str:
    return f"b{round(1000 * true_b):03d}"


def _calibrate(runs: list[Path], out: Path, capsys) -> dict:
    capsys.readouterr()
    assert main(["calibrate", *map(str, runs), "--out", str(out), "--json"]) == 0
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def _same_b(tmp_path: Path, capsys, rel: float, **recorded) -> None:
    """Tuning seed 0 at a true b of 0.1, recorded plainly and as `recorded` says
    (`_record`'s keywords): the same actions and, within rel, the same b."""
    plain, other = tmp_path / "plain.mcap", tmp_path / "other.mcap"
    _record(plain, 0, 0.1)
    _record(other, 0, 0.1, **recorded)
    a = _calibrate([plain], tmp_path / "plain.json", capsys)
    b = _calibrate([other], tmp_path / "other.json", capsys)
    assert a["n_actions"] == b["n_actions"] >= 3
    assert b["b"] == pytest.approx(a["b"], rel=rel)


def test_a_recording_three_times_faster_than_real_time_calibrates_the_same(
        tmp_path: Path, capsys) -> None:
    """The same episode recorded at real time and by a bridge at real_time_factor 3 (its
    actions a third as long in log time, /clock in sim time): the same actions, the same
    b, as the physics happened in sim time. The decisions' times pass through /clock's
    interpolation, the poses' stamps do not: ns apart, which MuJoCo's contacts carry to
    0.3% of b here (0.1218 against 0.1214)."""
    _same_b(tmp_path, capsys, 1e-2, rate=3.0)


def test_poses_are_read_at_their_stamps_not_at_their_arrival(tmp_path: Path, capsys) -> None:
    """The same episode, its poses logged as they were captured and logged 0-6 ms late
    (the recorder's receive jitter measured in the bringup recordings of
    results/calibration), stamped at capture: the same b. Read at their arrival, the tool's
    path would move in bursts, which the model's rollouts would replay."""
    _same_b(tmp_path, capsys, 1e-3, jitter_s=0.006)


def test_poses_stamped_on_another_clock_are_read_at_their_log_times(tmp_path: Path,
                                                                   capsys) -> None:
    """Stamps 100 s off the log times (a clock of its own): left aside, the same b."""
    _same_b(tmp_path, capsys, 1e-3, stamp_offset_s=100.0)


@pytest.mark.parametrize("true_b", [pytest.param(0.05, marks=pytest.mark.slow), 0.1])
def test_calibrate_recovers_a_known_b(tmp_path: Path, capsys, true_b: float) -> None:
    """The committed recordings of a cell whose true b is known: the estimate falls in the
    band that calibrating them with 20 other seeds gives (BAND), and that band is near the
    truth (within BIAS_BOUND x of it: the estimator's bias, measured over 20 seed sets in
    results/calibration/spread, is a matter of its own). No simulated episode here: the
    recordings are the same on every run and every machine, so only the calibration's own
    rollouts move between machines, and BAND is their spread."""
    runs = sorted(FIXTURES.glob(f"{_stem(true_b)}-*.mcap"))
    assert len(runs) == len(SEEDS)
    out = tmp_path / "cal.json"
    result = _calibrate(runs, out, capsys)
    assert result["n_actions"] >= 8 and result["level"] in ("low", "medium", "high")
    assert result["skipped"] == []
    low, high = BAND[true_b]
    assert low <= result["b"] <= high, result
    assert BIAS_BOUND[0] * true_b <= low and high <= BIAS_BOUND[1] * true_b
    ci = result["ci95"]
    assert ci[0] < result["b"] < ci[1] and ci[1] - ci[0] < result["b"]  # an interval, narrow
    assert "b = " in result["verdict"] and Path(result["plot"]).read_bytes()[:4] == b"\x89PNG"
    # the result goes straight back into the planner
    from tamp_planner.config import parse_uncertainty

    assert parse_uncertainty(str(out)) == result["b"]


def _no_action(path: Path, seed: int) -> Path:
    """A recording of push-high `seed` with one pose of each body and nothing else."""
    scene = make_scene("push-high", seed)
    log = Log(path, World(scene))
    log.state(T0, World(scene).get_state())
    log.close()
    path.with_suffix(".scene.yaml").write_text(scene.to_yaml())
    return path


def test_a_recording_with_no_action_to_fit_is_left_out_not_the_batch(tmp_path: Path,
                                                                     capsys) -> None:
    """One recording without an executed action beside good ones: calibrated from the good
    ones, the empty one named on stderr and in `skipped`."""
    empty = _no_action(tmp_path / "empty.mcap", 0)
    good = sorted(FIXTURES.glob(f"{_stem(0.1)}-*.mcap"))[:1]
    capsys.readouterr()
    assert main(["calibrate", str(good[0]), str(empty), "--out", str(tmp_path / "c.json"),
                 "--json"]) == 0
    captured = capsys.readouterr()
    result = json.loads(captured.out.strip().splitlines()[-1])
    assert result["n_actions"] >= 1 and len(result["skipped"]) == 1
    assert str(empty) in result["skipped"][0] and "no executed action" in result["skipped"][0]
    assert captured.err.count("warning: left out") == 1


def test_bad_recordings_are_one_line_and_exit_2(tmp_path: Path, capsys) -> None:
    text = tmp_path / "notes.mcap"
    text.write_text("not a recording\n")
    empty = _no_action(tmp_path / "empty.mcap", 1)
    scene = make_scene("push-high", 1)
    other = tmp_path / "other.mcap"
    other.write_bytes(empty.read_bytes())
    moved = dataclasses.replace(scene.objects[0], pose=(0.05, 0.1, 0.0))  # another scene
    other.with_suffix(".scene.yaml").write_text(
        dataclasses.replace(scene, objects=(moved,)).to_yaml())
    for path, needle in [(text, "not an MCAP file"), (empty, "no executed action"),
                         (other, "not at its pose in scene"),
                         (tmp_path / "none.mcap", "no such file")]:
        capsys.readouterr()
        assert main(["calibrate", str(path)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and needle in err[0], (path, err)


def write_fixtures() -> None:
    """Write the recordings `test_calibrate_recovers_a_known_b` calibrates (run this file as
    a script): b 0.05 and 0.1 on SEEDS, zstd-compressed."""
    FIXTURES.mkdir(parents=True, exist_ok=True)
    for true_b in TRUE_B:
        for seed in SEEDS:
            _record(FIXTURES / f"{_stem(true_b)}-push-high-{seed}.mcap", seed, true_b,
                    compress=True)


if __name__ == "__main__":
    write_fixtures()
