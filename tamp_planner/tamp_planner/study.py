"""Experiment harness: a grid of seeded episodes, resumable results, summary statistics.

`tamp sweep` writes DIR/results.jsonl (one episode per line, appended as each finishes,
so a killed sweep loses only the episodes in flight) and DIR/summary.csv, and prints the
summary as a Markdown table. Running the same command again skips finished episodes.

Planning time is wall-clock time, so it depends on the cores each episode gets: by default
one episode runs at a time on every core; `--workers N` runs N at once, each on
cores/N threads, which is faster overall but inflates each episode's planning time.
The time limit reads the work clock where DIR/bench.json gives the unloaded rate for the
episode's planner, scenario and threads (`with_clock`, `tamp_planner.workclock`), so that
load cannot change a verdict; else the wall clock.

Backends: a local process pool (default), or Ray (`--ray ADDRESS`, the optional `ray`
extra): every episode is a Ray task that asks for `ray_cpus` CPUs and plans on that many
threads; the records come back to this process and go to the same results file as they
finish. `--snapshots K` renders the first K seeds of every (scenario, planner, level) cell to
DIR/snapshots/<scenario>-<planner>-<level>-<seed>/; the episode sends its states back and
this process renders them, so it works the same with either backend.
"""

from __future__ import annotations

import csv
import hashlib
import json
import logging
import math
import os
import socket
from collections.abc import Iterable, Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from . import markdown
from .config import PlannerConfig, parse_uncertainty
from .episode import run_episode
from .reality import load_reality
from .records import Cell, Key, Record, cell, key, load_results
from .scenarios import make_scene
from .seeds import kind
from .stats import ci95, wilson95
from .task import config_of
from .workclock import BENCH_FILE, CLOCKS, WALL, WORK, check, rate_for, rates_of

RAY_OBJECT_STORE_BYTES = 256 * 2**20  #: object store of a local Ray instance (bytes). chosen.

@dataclass(frozen=True)
class Job:
    """One episode of a sweep: deterministic in (scenario, seed, level, planner, reality)."""

    scenario: str
    planner: str
    level: str
    seed: int
    reality: str = "exact"  #: a preset name or a reality file
    #: planner settings on top of the task's ((flat name, value), ...), `tamp sweep --set`
    settings: tuple[tuple[str, object], ...] = ()
    #: the clock the time limit reads and the work clock's steps/s (`with_clock`); not
    #: part of the key: a resumed sweep does not rerun an episode for them
    clock: str = WALL
    work_rate: float | None = None

    @property
    def key(self) -> Key:
        """Identity of the episode in results.jsonl (`records.key` of its record)."""
        return Key(self.scenario, self.planner, self.level, self.seed, self.reality)


def config_hash(cfg: PlannerConfig) -> str:
    """Short stable hash of every planner setting (12 hex digits)."""
    text = json.dumps(asdict(cfg), sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def grid(scenarios: Iterable[str], planners: Iterable[str], levels: Iterable[str],
         scenes: int, first_seed: int = 0, realities: Iterable[str] = ("exact",),
         settings: tuple[tuple[str, object], ...] = ()) -> list[Job]:
    """Every (scenario, level, planner, reality, seed) combination, seeds first_seed..
    first_seed+scenes-1, each with the planner `settings` on top of its task's."""
    return [Job(t, p, lv, s, r, settings) for t in scenarios for lv in levels for p in planners
            for r in realities for s in range(first_seed, first_seed + scenes)]


class ClockError(Exception):
    """The work clock asked for where no rate is known."""


def planning_threads(workers: int = 1, ray_address: str | None = None, ray_cpus: int = 1
                     ) -> int:
    """The threads each episode of `run_jobs` plans on."""
    if ray_address is not None:
        return ray_cpus
    return max(1, (os.cpu_count() or 1) // max(1, workers))


def with_clock(jobs: list[Job], out: Path, clock: str | None = None,
               work_rate: float | Path | None = None, threads: int = 1
               ) -> tuple[list[Job], list[str]]:
    """The jobs with the clock their time limit reads and the work clock's rate.

    work_rate: steps/s for every job, or a `tamp bench --json` file; None: out/bench.json.
    From a file, each job's rate is its planner's and scenario's (`rate_for`) on `threads`
    planning threads (`rates_of`). clock: "wall", "work", or None: work where a rate is
    known, else wall. Returns (the jobs, the cells "planner on scenario" left on the wall
    clock by clock None for want of a rate). Raises ClockError for clock "work" where a
    job has no rate, ValueError for a bad clock or rate."""
    if clock is not None and clock not in CLOCKS:
        raise ValueError(f"time limit clock must be one of {', '.join(CLOCKS)}, got {clock!r}")
    if isinstance(work_rate, (int, float)):
        check(WORK, float(work_rate))
        rates, source = {}, None
    else:
        source = Path(work_rate) if work_rate is not None else out / BENCH_FILE
        rates = rates_of(source, threads)
    placed, missing = [], []
    for job in jobs:
        rate = (float(work_rate) if source is None
                else rate_for(rates, job.planner, job.scenario))
        if rate is None:
            what = f"{job.planner} on {job.scenario}"
            if clock == WORK:
                raise ClockError(f"no rate for {what} at {threads} thread(s) in {source}: "
                                 "the work clock needs one (tamp bench --json, or "
                                 "--work-rate STEPS_PER_S)")
            if clock is None and what not in missing:
                missing.append(what)
        chosen = clock or (WALL if rate is None else WORK)
        placed.append(replace(job, clock=chosen, work_rate=rate))
    return placed, missing


def run_job(job: Job, nthread: int | None = None,
            states: list[np.ndarray] | None = None) -> Record:
    """Run one episode on `nthread` planning threads; the record holds every
    `tamp episode --json` field plus the level, the scene seed and the configuration hash.
    If `states` is a list, the state (nstate,) after each action is appended to it."""
    scene = make_scene(job.scenario, job.seed)
    cfg = config_of(scene, **{**dict(job.settings), "nthread": nthread})

    def on_action(_i: int, _decision: object, state: np.ndarray) -> None:
        if states is not None:
            states.append(np.array(state))

    result = run_episode(scene, job.planner, parse_uncertainty(job.level), job.seed, cfg,
                         on_action=on_action, reality=load_reality(job.reality),
                         time_limit_clock=job.clock, work_rate=job.work_rate)
    record = Record(**result.to_dict())
    record.update(level=job.level, scene_seed=job.seed, config_hash=config_hash(cfg),
                  reality=job.reality, seeds=kind(job.seed),
                  settings=dict(job.settings))
    return record


Work = tuple[Job, int | None, bool]  #: (job, planning threads, keep the states)
Done = tuple[Job, dict, list[np.ndarray]]  #: (job, record, states after each action or [])


class BackendError(Exception):
    """The Ray backend cannot start: the extra is missing or the cluster is unreachable."""


def _work(work: Work) -> Done:
    """One episode for a worker process or a Ray task."""
    job, nthread, keep = work
    states: list[np.ndarray] = []
    record = run_job(job, nthread, states if keep else None)
    return job, record, states


def snapshot_keys(jobs: list[Job], k: int) -> set[Key]:
    """Keys of the first (lowest) k seeds of every (scenario, planner, level, reality) cell."""
    cells: dict[tuple[str, str, str, str], list[int]] = {}
    for j in jobs:
        cells.setdefault((j.scenario, j.planner, j.level, j.reality), []).append(j.seed)
    return {(t, p, lv, s, r) for (t, p, lv, r), seeds in cells.items()
            for s in sorted(set(seeds))[:k]}


def write_snapshots(job: Job, record: Record, states: list[np.ndarray], out: Path) -> list[Path]:
    """An episode's snapshots as `tamp episode --render` writes them, in
    out/snapshots/<scenario>-<planner>-<level>-<seed>/; returns the PNG paths."""
    from .render import render_episode

    return render_episode(make_scene(job.scenario, job.seed), states, record["success"],
                          record["failure"], out / "snapshots" / _snapshot_name(job))


def _snapshot_name(job: Job) -> str:
    """<scenario>-<planner>-<level>-<seed>, and -<reality> off the exact one (a file's stem)."""
    name = f"{job.scenario}-{job.planner}-{job.level}-{job.seed}"
    return name if job.reality == "exact" else f"{name}-{Path(job.reality).stem}"


def _local(work: list[Work], workers: int) -> Iterator[Done]:
    """The episodes in order, here (workers <= 1) or on a process pool of `workers`."""
    if workers <= 1:
        yield from map(_work, work)
        return
    pool = ProcessPoolExecutor(max_workers=workers)
    try:
        yield from pool.map(_work, work)
    finally:
        pool.shutdown(cancel_futures=True)


def _check_reachable(address: str, timeout_s: float = 5.0) -> None:
    """Raise BackendError unless a TCP connection to host:port (ray:// allowed) opens."""
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    if not sep or not host or not port.isdigit():
        raise BackendError(f"bad Ray address {address!r}: want local, auto or HOST:PORT")
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout_s).close()
    except OSError as exc:
        raise BackendError(f"cannot reach the Ray cluster at {address}: {exc}") from None


def _ray_connect(address: str) -> tuple[Any, bool]:
    """Import ray and connect: 'local' starts an instance on this machine's cores, 'auto'
    finds a running cluster, HOST:PORT connects to one. Returns (ray, started)."""
    try:
        import ray
    except ImportError:
        raise BackendError("install the ray extra: pip install tamp_planner[ray]") from None
    if ray.is_initialized():  # the caller's own session: use it, leave it running
        return ray, False
    opts = dict(include_dashboard=False, log_to_driver=False, logging_level=logging.WARNING)
    if address == "local":  # records are small: a small object store fits any /dev/shm
        opts.update(num_cpus=os.cpu_count() or 1, object_store_memory=RAY_OBJECT_STORE_BYTES)
    elif address != "auto":
        _check_reachable(address)
    try:
        ray.init(address=address, **opts)
    except (ConnectionError, TimeoutError, ValueError, RuntimeError, ImportError) as exc:
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise BackendError(f"cannot connect to Ray at {address}: {reason}") from None
    return ray, True


def _ray(work: list[Work], address: str, cpus: int) -> Iterator[Done]:
    """The episodes as Ray tasks of `cpus` CPUs each, yielded as they finish."""
    ray, started = _ray_connect(address)
    pending: list = []
    try:
        task = ray.remote(num_cpus=cpus, max_retries=0)(_work)
        pending = [task.remote(w) for w in work]
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            yield ray.get(ready[0])
    finally:
        for ref in pending:
            ray.cancel(ref)
        if started:
            ray.shutdown()


def run_jobs(jobs: list[Job], out: Path, workers: int = 1, ray_address: str | None = None,
             ray_cpus: int = 1, snapshots: int = 0) -> Iterator[dict]:
    """Run the jobs not yet in out/results.jsonl, appending each record as it finishes.

    Locally, `workers` episodes run at once on cores/workers threads each. With
    `ray_address` ('local', 'auto' or HOST:PORT) each episode is a Ray task of `ray_cpus`
    CPUs and threads. The first `snapshots` seeds of each cell run now are rendered first.
    Raises BackendError (on the first next()) if Ray cannot be used."""
    out.mkdir(parents=True, exist_ok=True)
    path = out / "results.jsonl"
    done = {key(r) for r in load_results(path)}
    todo = [j for j in jobs if j.key not in done]
    if not todo:
        return
    shots = snapshot_keys(jobs, snapshots)
    if ray_address is None:
        nthread = planning_threads(workers)
        results = _local([(j, nthread, j.key in shots) for j in todo], workers)
    else:
        results = _ray([(j, ray_cpus, j.key in shots) for j in todo], ray_address, ray_cpus)
    with path.open("a") as sink:
        try:
            for job, record, states in results:
                if job.key in shots:
                    write_snapshots(job, record, states, out)
                sink.write(json.dumps(record) + "\n")
                sink.flush()
                yield record
        finally:
            results.close()  # stops the pool or the Ray tasks still running


def thirds(speeds: list[float]) -> tuple[float, float]:
    """Mean action speed (m/s) over the first and over the last third (rounded up) of an
    episode's actions: the adaptivity of Sec. 8.2 (fast first, slow near the target)."""
    k = math.ceil(len(speeds) / 3)
    return float(np.mean(speeds[:k])), float(np.mean(speeds[-k:]))


def _mean_thirds(rs: list[Record]) -> tuple[float, float]:
    """`thirds` averaged over the episodes of 3 actions or more (nan if there are none)."""
    pairs = [thirds(r["action_speeds"]) for r in rs if len(r["action_speeds"]) >= 3]
    if not pairs:
        return math.nan, math.nan
    first, last = np.mean(pairs, axis=0)
    return float(first), float(last)


def summarize(records: list[Record]) -> list[dict]:
    """Per (scenario, planner, level, reality), in order of scenario, planner, reality and
    uncertainty: episodes, success rate, mean times with 95% CI, actions, speeds."""
    groups: dict[Cell, list[Record]] = {}
    for r in records:
        groups.setdefault(cell(r), []).append(r)
    rows = []
    order = sorted(groups.items(),
                   key=lambda kv: (kv[0][0], kv[0][1], kv[0][3], kv[1][0]["uncertainty_b"]))
    for (scenario, planner, level, reality), rs in order:
        total = np.array([r["total_time_s"] for r in rs])
        speeds = [s for r in rs for s in r["action_speeds"]]
        first, last = _mean_thirds(rs)
        rows.append({
            "scenario": scenario, "planner": planner, "level": level, "reality": reality,
            "uncertainty_b": rs[0]["uncertainty_b"], "episodes": len(rs),
            "success_rate": float(np.mean([r["success"] for r in rs])),
            "mean_total_time_s": float(total.mean()), "total_time_ci95_s": ci95(total),
            "mean_actions": float(np.mean([r["n_actions"] for r in rs])),
            "mean_action_speed": float(np.mean(speeds)) if speeds else 0.0,
            "speed_first_third": first, "speed_last_third": last,
            "mean_planning_time_s": float(np.mean([r["planning_time_s"] for r in rs])),
            "mean_execution_time_s": float(np.mean([r["execution_time_s"] for r in rs])),
        })
    return rows


def write_summary(rows: list[dict], path: Path) -> None:
    """summary.csv with one row per (scenario, planner, level)."""
    if not rows:
        return
    with path.open("w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def markdown_table(rows: list[dict]) -> str:
    """The summary as a Markdown table."""
    head = ["scenario", "level (b)", "planner", "reality", "episodes", "success",
            "mean actions", "mean speed (m/s)", "speed first/last third (m/s)",
            "total time (s, ±95% CI)", "planning (s)"]
    return markdown.table(head, ([
        r["scenario"], f"{r['level']} ({r['uncertainty_b']:g})", r["planner"],
        _reality_name(r), f"{r['episodes']}", f"{100 * r['success_rate']:.0f}%",
        f"{r['mean_actions']:.1f}", f"{r['mean_action_speed']:.2f}", _thirds_cell(r),
        f"{r['mean_total_time_s']:.1f} ± {r['total_time_ci95_s']:.1f}",
        f"{r['mean_planning_time_s']:.1f}"] for r in rows))


def _reality_name(row: dict) -> str:
    """A row's reality as a short name (a file's stem)."""
    return Path(row.get("reality", "exact")).stem


def _thirds_cell(row: dict) -> str:
    """'first / last' third speeds, or a dash when no episode had 3 actions."""
    first, last = row["speed_first_third"], row["speed_last_third"]
    return "–" if math.isnan(first) else f"{first:.2f} / {last:.2f}"




PLOT_DODGE_B = 0.0015  #: sideways offset between a plot's lines, in units of b
MARKERS = "os^Dv<>"


def plot(rows: list[dict], out: Path) -> list[Path]:
    """The paper's Fig. 7: success rate and total time against the uncertainty level, one
    panel per scenario, one line per planner, 95% intervals as error bars. Returns the PNGs."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scenarios = sorted({r["scenario"] for r in rows})
    lines = sorted({(r["planner"], r.get("reality", "exact")) for r in rows})
    several = len({reality for _, reality in lines}) > 1
    paths = []
    for name, ylabel in (("success_rate", "success rate (%)"), ("total_time", "total time (s)")):
        fig, axes = plt.subplots(1, len(scenarios), figsize=(5 * len(scenarios), 3.6),
                                 squeeze=False)
        for ax, scenario in zip(axes[0], scenarios, strict=True):
            for i, (planner, reality) in enumerate(lines):
                points = sorted((r for r in rows if r["scenario"] == scenario
                                 and r["planner"] == planner
                                 and r.get("reality", "exact") == reality),
                                key=lambda r: r["uncertainty_b"])
                if not points:
                    continue
                # dodged sideways, so that equal lines (MPC and UAMPC at 100%) both show
                dx = (i - (len(lines) - 1) / 2) * PLOT_DODGE_B
                b = [r["uncertainty_b"] + dx for r in points]
                if name == "success_rate":
                    y = [100 * r["success_rate"] for r in points]
                    ci = [wilson95(round(r["success_rate"] * r["episodes"]), r["episodes"])
                          for r in points]
                    err = [[max(0.0, v - 100 * lo) for v, (lo, _) in zip(y, ci, strict=True)],
                           [max(0.0, 100 * hi - v) for v, (_, hi) in zip(y, ci, strict=True)]]
                else:
                    y = [r["mean_total_time_s"] for r in points]
                    err = [r["total_time_ci95_s"] for r in points]
                label = planner.upper() + (f" ({Path(reality).stem})" if several else "")
                ax.errorbar(b, y, yerr=err, marker=MARKERS[i % len(MARKERS)], capsize=3,
                            label=label)
            levels = sorted({r["uncertainty_b"] for r in rows if r["scenario"] == scenario})
            ax.set_xticks(levels)  # the levels themselves, not the dodged positions
            if len(levels) == 1:
                half = (len(lines) / 2 + 1) * PLOT_DODGE_B  # every dodged line inside
                ax.set_xlim(levels[0] - half, levels[0] + half)
            ax.set_title(scenario)
            ax.set_xlabel("uncertainty level b")
            ax.set_ylabel(ylabel)
            ax.grid(alpha=0.3)
            ax.legend()
        fig.tight_layout()
        path = out / f"{name}.png"
        fig.savefig(path, dpi=120)
        plt.close(fig)
        paths.append(path)
    return paths
