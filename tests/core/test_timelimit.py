"""The time limit's clock: wall (the robot's waits as measured) or work (the decisions'
physics steps at a reference rate), and where a sweep takes the rate from.

A loaded machine is simulated without reading a real clock: the planner and its pipeline
time themselves on a virtual clock that only the planner's own `busy_s` per decision
advances, so the wall-clock figures are deterministic and the tests do not time anything.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from types import SimpleNamespace

import pytest

from tamp_planner import episode, lookahead, planners, study
from tamp_planner.cli import main
from tamp_planner.episode import EpisodeResult, Executor, Names, Progress, run_episode, run_loop
from tamp_planner.planners import make_planner
from tamp_planner.report import clock_line, report
from tamp_planner.scenarios import make_scene
from tamp_planner.streams import episode_streams
from tamp_planner.task import config_of
from tamp_planner.workclock import rate_for, rates_of, work_wait
from tamp_planner.world import World

RATE = 74_508.0  #: steps/s, the 1-thread rate of tampc/push-low in results/risk/study


class VirtualTime:
    """A `time` module stand-in whose perf_counter only the planner's busy time moves."""

    def __init__(self) -> None:
        self.now = 0.0

    def perf_counter(self) -> float:
        return self.now


def _loaded(monkeypatch: pytest.MonkeyPatch, busy_s: float) -> None:
    """Every decision of the episodes that follow takes busy_s more on the wall clock (its
    steps unchanged), as on a machine whose other work stretches it."""
    clock = VirtualTime()
    monkeypatch.setattr(lookahead, "time", clock)
    monkeypatch.setattr(planners, "time", clock)
    make = episode.make_policy

    def slow_planner(*args, **kwargs):
        planner = make(*args, **kwargs)
        decide = planner._decide

        def busy(state):
            clock.now += busy_s
            return decide(state)

        planner._decide = busy
        return planner

    monkeypatch.setattr(episode, "make_policy", slow_planner)


def _mpc(**kw) -> EpisodeResult:
    """MPC on push-low, seed 1, b = 0: 6 cheap decisions, 5 of them prepared (`kept`)."""
    return run_episode(make_scene("push-low", 1), "mpc", 0.0, 1, **kw)


def test_a_decision_costs_its_steps_and_a_prepared_one_only_what_outlasts_the_action() -> None:
    assert work_wait(20_000, 0, 0.0, 10_000.0) == 2.0  # from scratch: all of it
    assert work_wait(5_000, 5_000, 0.9, 10_000.0) == 0.0  # prepared within the action
    assert work_wait(15_000, 12_000, 0.9, 10_000.0) == pytest.approx(0.3 + 0.3)  # overrun + repair
    # repaired at rest 0.55 s into a 0.9 s action: a repair of 0.3 s is hidden, one of 0.5 s
    # shows 0.15 s; a preparation that ends after the rest delays the repair's start
    assert work_wait(8_000, 5_000, 0.9, 10_000.0, rest_s=0.55) == 0.0
    assert work_wait(10_000, 5_000, 0.9, 10_000.0, rest_s=0.55) == pytest.approx(0.15)
    assert work_wait(10_000, 7_000, 0.9, 10_000.0, rest_s=0.55) == pytest.approx(0.1)
    assert work_wait(15_000, 12_000, 0.9, 10_000.0, rest_s=0.9) == pytest.approx(0.6)
    progress = Progress(clock="work", rate=10_000.0)
    for steps, prepared, wait, executed in ((20_000, 0, 7.0, None), (15_000, 12_000, 5.0, 0.9)):
        info = {"wait_s": wait, "compute_s": wait, "steps": steps, "prepared_steps": prepared,
                "repair": "x", "prediction_error_m": None}
        progress.add(SimpleNamespace(info=info), executed)
        progress.execution_s += 0.9
    assert progress.work == pytest.approx([2.0, 0.6])
    assert progress.total_s == pytest.approx(12.0 + 1.8)
    assert progress.clocked_s == progress.work_total_s == pytest.approx(2.6 + 1.8)
    with pytest.raises(ValueError):
        Progress(clock="work")  # the work clock needs a rate
    with pytest.raises(ValueError):
        Progress(clock="cpu", rate=1.0)


def test_a_loaded_machine_times_out_on_the_wall_clock_and_not_on_the_work_clock(
        monkeypatch: pytest.MonkeyPatch) -> None:
    idle = _mpc(work_rate=RATE)
    assert idle.success and idle.n_actions == 6 and idle.time_limit_clock == "wall"
    _loaded(monkeypatch, busy_s=5.0)  # each decision 5 s of wall compute, 0.9 s actions
    wall = _mpc(time_limit_s=10.0, work_rate=RATE)
    assert wall.failure == "timeout" and wall.n_actions == 2  # 5 + 0.9 + 4.1 + 0.9 >= 10
    assert wall.time_limit_clock == "wall" and wall.time_limit_s == 10.0
    work = _mpc(time_limit_s=10.0, time_limit_clock="work", work_rate=RATE)
    assert work.success and work.action_speeds == idle.action_speeds
    assert work.total_time_s > 25.0  # the wall clock's total, past the limit
    assert work.time_limit_clock == "work" and work.work_rate_steps_per_s == RATE
    # the work clock is the idle episode's, to the bit: steps and execution, no wall time
    assert work.decision_work_s == idle.decision_work_s and len(work.decision_work_s) == 6
    assert work.work_total_s == idle.work_total_s < 10.0
    assert work.work_total_s == pytest.approx(
        work.execution_time_s + work.decision_steps[0] / RATE)  # the 5 kept: hidden


def test_a_slow_reference_rate_times_out_on_the_work_clock_only(
        monkeypatch: pytest.MonkeyPatch) -> None:
    _loaded(monkeypatch, busy_s=0.0)  # the wall clock sees no planning at all
    wall = _mpc(time_limit_s=10.0, work_rate=1_000.0)
    assert wall.success and wall.total_time_s == wall.execution_time_s < 10.0
    assert wall.work_total_s > 10.0  # recorded beside it, not judged
    work = _mpc(time_limit_s=10.0, time_limit_clock="work", work_rate=1_000.0)
    assert work.failure == "timeout" and work.n_actions < wall.n_actions
    assert work.work_total_s >= 10.0 and work.decision_work_s == wall.decision_work_s[
        :work.n_actions]


def test_records_say_their_clock_and_older_ones_still_read() -> None:
    r = _mpc(time_limit_clock="work", work_rate=RATE)
    d = json.loads(json.dumps(r.to_dict()))
    assert (d["time_limit_s"], d["time_limit_clock"], d["work_rate_steps_per_s"]) == (
        180.0, "work", RATE)
    assert EpisodeResult.from_dict(d) == r
    new = {"time_limit_s", "time_limit_clock", "work_rate_steps_per_s", "work_total_s",
           "decision_work_s"}
    old = EpisodeResult.from_dict({k: v for k, v in d.items() if k not in new})
    assert old.time_limit_clock == "wall" and old.work_total_s is None  # the clock they had
    with pytest.raises(ValueError):
        _mpc(time_limit_clock="work")
    with pytest.raises(ValueError):
        _mpc(work_rate=-1.0)


def _bench(path: Path, threads: int) -> Path:
    """A bench.json: tampc/push-low at 100,000 steps/s on 1 thread, 180,000 on `threads`."""
    paired = {"steps": [100_000.0] * 3, "one_thread_s": [1.0] * 3, "decision_s": [1 / 1.8] * 3}
    path.write_text(json.dumps({"machine": {"cpus": threads}, "workloads": {
        "tampc/push-low/first": {"threads": threads, "paired": paired}}}))
    return path


def test_a_sweep_takes_the_rate_for_its_threads_from_its_bench(tmp_path: Path) -> None:
    bench = _bench(tmp_path / "bench.json", 2)
    assert rates_of(bench, 1) == {"tampc/push-low/first": pytest.approx(100_000.0)}
    assert rates_of(bench, 2) == {"tampc/push-low/first": pytest.approx(180_000.0)}
    assert rates_of(bench, 3) == {} and rates_of(tmp_path / "none.json") == {}
    jobs = study.grid(["push-low", "clutter"], ["tampc", "mpc"], ["none"], 1)
    placed, walled = study.with_clock(jobs, tmp_path, threads=1)
    by = {(j.planner, j.scenario): j for j in placed}
    assert by["mpc", "push-low"].clock == "work"  # TAMPC's push-low workload stands for it
    assert by["mpc", "push-low"].work_rate == pytest.approx(100_000.0)
    assert by["tampc", "clutter"].clock == "wall" and by["tampc", "clutter"].work_rate is None
    assert walled == ["tampc on clutter", "mpc on clutter"]
    assert all(j.clock == "wall" for j in study.with_clock(jobs, tmp_path, "wall", None, 1)[0])
    with pytest.raises(study.ClockError):
        study.with_clock(jobs, tmp_path, "work", None, 1)  # clutter has no rate
    fixed, walled = study.with_clock(jobs, tmp_path / "elsewhere", None, 5e4, 1)
    assert walled == [] and {(j.clock, j.work_rate) for j in fixed} == {("work", 5e4)}
    assert rate_for(rates_of(bench, 2), "tampc", "push-low") == pytest.approx(180_000.0)


def test_tamp_sweep_reads_the_clock_from_the_bench_and_warns_without_one(
        tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    args = ["sweep", "--scenarios", "push-low", "--planners", "mpc", "--levels", "none",
            "--scenes", "1"]
    threads = study.planning_threads()  # one episode at a time, on every core
    benched = tmp_path / "benched"
    benched.mkdir()
    _bench(benched / "bench.json", max(2, threads))
    assert main([*args, "--out", str(benched)]) == 0
    (record,) = [json.loads(x) for x in (benched / "results.jsonl").open()]
    assert record["time_limit_clock"] == "work" and record["success"]
    rate = 100_000.0 if threads == 1 else 180_000.0
    assert record["work_rate_steps_per_s"] == pytest.approx(rate)
    assert "warning" not in capsys.readouterr().err
    assert ("Time limit 180 s, judged on the work clock (each decision's physics steps at "
            f"{rate:,.0f} steps/s) in 1 episodes (0 timeouts).") in report(benched)
    assert main([*args, "--out", str(tmp_path / "bare")]) == 0
    err = capsys.readouterr().err
    assert "tamp: warning: no rate in" in err and "mpc on push-low" in err
    (record,) = [json.loads(x) for x in (tmp_path / "bare" / "results.jsonl").open()]
    assert record["time_limit_clock"] == "wall" and record["work_total_s"] is None
    assert main([*args, "--out", str(tmp_path / "bare2"), "--time-limit-clock", "work"]) == 2
    assert "the work clock needs one" in capsys.readouterr().err


def test_the_report_names_each_clock_with_its_timeouts_and_is_silent_for_old_records() -> None:
    work = {"time_limit_s": 180.0, "time_limit_clock": "work", "failure": None,
            "work_rate_steps_per_s": 74_508.0}
    wall = {"time_limit_s": 180.0, "time_limit_clock": "wall", "failure": "timeout"}
    assert clock_line([{"failure": "timeout"}]) is None
    assert clock_line([work, work, wall, {"failure": None}]) == (
        "Time limit 180 s, judged on the work clock (each decision's physics steps at 74,508 "
        "steps/s) in 2 episodes (0 timeouts) and the wall clock (the robot's waits as "
        "measured) in 2 episodes (1 timeout).")


def test_tamp_episode_clock_flags(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    base = ["episode", "--scenario", "push-low", "--planner", "mpc", "--uncertainty", "none",
            "--seed", "1"]
    for bad in (["--work-rate", "0"], ["--work-rate", "nan"], ["--work-rate", "nowhere.json"],
                ["--time-limit-clock", "cpu"]):
        with pytest.raises(SystemExit) as exit_:
            main([*base, *bad])
        assert exit_.value.code == 2
        assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert main([*base, "--time-limit-clock", "work"]) == 2
    assert "needs a rate" in capsys.readouterr().err
    bench = _bench(tmp_path / "bench.json", 2)
    assert main([*base, "--planner", "tampc", "--scenario", "clutter", "--work-rate",
                 str(bench)]) == 2  # no clutter workload
    assert "no rate for tampc on clutter" in capsys.readouterr().err
    # MPC on push-low: TAMPC's workload stands for it; on 1 thread, the 1-thread rate
    assert main([*base, "--json", "--set", "nthread=1", "--work-rate", str(bench)]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["time_limit_clock"] == "work"
    assert d["work_rate_steps_per_s"] == pytest.approx(100_000.0)
    assert main([*base, "--work-rate", "50000", "--time-limit-clock", "wall"]) == 0
    text = capsys.readouterr().out
    assert "on the work clock (50,000 steps/s)" in text and "on the wall clock" in text


class _RealTime(Executor):
    """The in-process world at the pace of the wall clock, as over ROS (mostly asleep)."""

    realtime = True

    def execute(self, action):
        t0 = time.perf_counter()
        simulated = super().execute(action)
        time.sleep(max(0.0, simulated - (time.perf_counter() - t0)))
        return simulated


def test_over_real_time_the_work_clock_charges_the_same_steps() -> None:
    """Preparing in a thread beside the action (`Execution.realtime`, the ROS side) notes
    the same prepared steps as preparing after it: the work clock is the in-process one."""
    scene = make_scene("push-low", 1)
    cfg = config_of(scene, nthread=1)
    streams = episode_streams(1)
    world = World(scene, cfg.physics)
    planner = make_planner("mpc", world, cfg, 0.0, streams.planner)
    execution = _RealTime(scene, cfg, 0.0, streams.execution)
    try:
        live = run_loop(world, planner, execution, cfg, Names.of(scene, "mpc", 0.0, 1),
                        work_rate=RATE)
    finally:
        planner.close()
        execution.close()
    local = _mpc(cfg=cfg, work_rate=RATE)
    assert live.action_speeds == local.action_speeds and live.repairs[1:] == ["kept"] * 5
    assert live.decision_work_s == local.decision_work_s
    assert live.time_limit_clock == "wall"
