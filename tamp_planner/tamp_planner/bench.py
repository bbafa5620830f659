"""`tamp bench`: how fast decisions are, next to what the physics allows on this machine.

For each fixed, seeded workload (a planner's decision on a scene) it reports the median
and 95th-percentile decision time over repeated runs, the physics steps the decision
simulated and the steps per second it achieved. Alongside, on the same model:

  bare rollout  the very batches of the decision (same initial states, controls and
                noise forces) replayed one after another as batched `mujoco.rollout`
                calls on its own pool of as many threads: the stock limit, physics with no
                planner code around it. The planner's `Team` runs the batches from one
                queue with no barrier between them, so it can beat this (efficiency > 1);
  1 thread      the same decision (same seed, so the same work) on one thread;
  serial loop   a Python `mj_step` loop over a sample of the decision's rows (the naive way).

An episode workload (`episode/<planner>/<scenario>`) runs a whole in-process episode three
times (`EPISODE_MODES`): with the next decision prepared during each action
(`tamp_planner.lookahead`) and repaired from the observation at rest, the same repaired at
t_rest's end, and every decision made from scratch: how much of its total time the robot
waits for the planner (planning_time_s / total_time_s), the planning work, the physics
steps per decision and the share of the decisions kept, re-evaluated and re-planned.
Those waits are wall-clock: they say how loaded the machine was.

The measurements are paired. Repeat r decides from seed r: `tries` times in turn, it
times the decision on every core, replays its calls bare and times the 1-thread
decision, and keeps the least reading of each. A 2-core virtual machine's speed drifts
by 10-20% over seconds, and any other process on it stalls one of the two threads, so
figures taken in separate phases, or a single reading each, compare that noise rather
than the code. The ratios are the medians over the repeats of the per-repeat ratios:

  efficiency        = bare replay time / decision time   (1.0: no overhead at all)
  thread_scaling    = 1-thread decision time / every-core decision time
  speedup_vs_serial = achieved steps/s / serial loop steps/s
"""

from __future__ import annotations

import os
import resource
import time
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import mujoco.rollout
import numpy as np

from . import markdown
from .config import PlannerConfig
from .planners import PLANNERS, Decision, make_planner
from .rollout import Rollouts
from .scenarios import SCENARIOS, make_scene
from .task import config_of
from .world import World


@dataclass(frozen=True)
class Workload:
    """A planner's decision on a seeded scene; `warm` times the second decision."""

    planner: str
    scenario: str
    warm: bool = False
    b: float = 0.075
    seed: int = 1

    @property
    def name(self) -> str:
        """e.g. tampc/push-low/first."""
        return f"{self.planner}/{self.scenario}/{'warm' if self.warm else 'first'}"


WORKLOADS = (
    Workload("tampc", "push-low"), Workload("tampc", "push-low", warm=True),
    Workload("tampc", "push-high"), Workload("tampc", "push-high", warm=True),
    Workload("uampc", "push-high"), Workload("mpc", "push-high"),
    Workload("tampc", "clutter"),
)


@dataclass(frozen=True)
class EpisodeWorkload:
    """A whole seeded in-process episode, with and without the lookahead."""

    planner: str
    scenario: str
    b: float = 0.075
    seed: int = 1

    @property
    def name(self) -> str:
        """e.g. episode/tampc/push-high."""
        return f"episode/{self.planner}/{self.scenario}"


EPISODE_WORKLOADS = (EpisodeWorkload("tampc", "push-high"),
                     EpisodeWorkload("tampc", "push-changing"),
                     EpisodeWorkload("tampc", "clutter"))


#: an episode workload's modes: the pipeline repairing at rest, at t_rest's end, and off
EPISODE_MODES = {"at-rest": {"lookahead_at_rest": True},
                 "at-end": {"lookahead_at_rest": False}, "scratch": {"lookahead": False}}


def run_episode_workload(w: EpisodeWorkload) -> dict:
    """{mode: figures} of one episode workload (`EPISODE_MODES`), each with success,
    n_actions, total/planning/compute times (s), the waiting fraction, the median physics
    steps per decision and how many decisions were of each repair."""
    from .episode import run_episode

    out = {}
    for mode, settings in EPISODE_MODES.items():
        scene = make_scene(w.scenario, w.seed)
        cfg = config_of(scene, nthread=os.cpu_count() or 1, **settings)
        r = run_episode(scene, w.planner, w.b, w.seed, cfg)
        out[mode] = {
            "success": r.success, "n_actions": r.n_actions, "total_time_s": r.total_time_s,
            "planning_time_s": r.planning_time_s, "planning_compute_s": r.planning_compute_s,
            "waiting_fraction": r.planning_time_s / r.total_time_s,
            "steps_per_decision": float(np.median(r.decision_steps)),
            "repairs": {k: r.repairs.count(k) for k in sorted(set(r.repairs))}}
    return out


Call = tuple[np.ndarray, np.ndarray, int]


class BareReplay:
    """Replays recorded rollout calls through bare `mujoco.rollout`, outputs preallocated."""

    def __init__(self, world: World, nthread: int) -> None:
        self.model = world.model
        self.nstate = world.index.nstate
        self._datas = [mujoco.MjData(self.model) for _ in range(nthread)]
        self._pool = mujoco.rollout.Rollout(nthread=nthread if nthread > 1 else 0)

    def close(self) -> None:
        """Stop the thread pool."""
        self._pool.close()

    def replay(self, calls: list[Call]) -> float:
        """Wall time (s) of the calls back to back."""
        outputs = [np.empty(c[1].shape[:2] + (self.nstate,)) for c in calls]
        t0 = time.perf_counter()
        for (x0, ctrl, spec), out in zip(calls, outputs, strict=True):
            self._pool.rollout(self.model, self._datas, x0, ctrl, control_spec=spec, state=out)
        return time.perf_counter() - t0


class _Decider:
    """Times one workload's decision for a seed on a pool of a given thread count."""

    def __init__(self, w: Workload, world: World, cfg: PlannerConfig) -> None:
        self.w, self.world, self.cfg = w, world, cfg
        self.pool = Rollouts(world, cfg.nthread)
        self.x0 = world.get_state()

    def decide(self, seed: int) -> tuple[Decision, int, list[Call]]:
        """(the timed decision, its physics steps, the rollout calls it made)."""
        planner = make_planner(self.w.planner, self.world, self.cfg, self.w.b,
                               np.random.default_rng(seed), self.pool)
        # a prior's variant pools (param_prior) are the planner's own: their calls count
        # too (replayed on the nominal model: the same shapes, the same work), and they
        # are closed with it
        variants = [] if planner.sample_pool is self.pool else planner.sample_pool.pools
        pools = [self.pool, *variants]
        try:
            state = self.x0
            if self.w.warm:
                first = planner.decide(state)  # then decide again from one of its outcomes
                state = (first.samples[first.chosen, 0] if first.samples.size
                         else planner.predict(state, first.action))  # MPC samples none
            before = self.pool.steps_simulated
            for pool in pools:
                pool.calls = []
            decision = planner.decide(state)
            calls = [call for pool in pools for call in pool.calls or []]
        finally:
            for pool in pools:
                pool.calls = None
            for pool in variants:
                pool.close()
        return decision, self.pool.steps_simulated - before, calls


def paired_runs(w: Workload, cfg: PlannerConfig, repeats: int, tries: int = 3) -> dict:
    """Per repeat r (seed r), each the least of `tries` interleaved readings: the
    every-core decision time, its bare replay time and the 1-thread decision time (s);
    plus every every-core decision time, the steps, the calls made and the world."""
    world = World(make_scene(w.scenario, w.seed), cfg.physics)
    full, one = _Decider(w, world, cfg), _Decider(w, world, cfg.replace(nthread=1))
    bare = BareReplay(world, cfg.nthread)
    full.decide(0)  # warm up the threads and caches
    runs: dict = {"decision_s": [], "bare_s": [], "one_thread_s": [], "steps": [], "calls": [],
                  "every_decision_s": []}
    for r in range(repeats):
        readings = np.empty((tries, 3))
        for i in range(tries):
            decision, steps, calls = full.decide(r)
            readings[i] = (decision.decision_time_s, bare.replay(calls),
                           one.decide(r)[0].decision_time_s)
        for key, value in zip(("decision_s", "bare_s", "one_thread_s"), readings.min(axis=0),
                              strict=True):
            runs[key].append(float(value))
        runs["every_decision_s"] += readings[:, 0].tolist()
        runs["steps"].append(steps)
        runs["calls"].append(calls)
    for pool in (full.pool, one.pool, bare):
        pool.close()
    runs["world"] = world
    return runs


def serial_step_rate(world: World, calls: list[Call], rows: int = 4, tries: int = 3) -> float:
    """Steps per second of a Python mj_step loop over the first row of the first `rows`
    calls (the best of `tries` passes)."""
    model, data = world.model, mujoco.MjData(world.model)
    nu = model.nu
    sample = calls[:rows]
    steps, best = sum(len(c[1][0]) for c in sample), float("inf")
    for _ in range(tries):
        t0 = time.perf_counter()
        for x0, ctrl, _spec in sample:
            mujoco.mj_setState(model, data, x0[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
            for u in ctrl[0]:
                data.ctrl[:] = u[:nu]
                if len(u) > nu:
                    data.qfrc_applied[:] = u[nu:]
                mujoco.mj_step(model, data)
        best = min(best, time.perf_counter() - t0)
    return steps / best


def peak_rss_mb() -> float:
    """Peak resident memory of this process so far (MiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def run_workload(w: Workload, repeats: int, cfg: PlannerConfig | None = None,
                 tries: int = 3) -> dict:
    """Every figure of one workload (see the module docstring). The decision times are
    over all repeats x tries; `paired` holds the per-repeat least times (s) and steps the
    ratios are taken over."""
    nthread = os.cpu_count() or 1
    cfg = (cfg or config_of(make_scene(w.scenario, w.seed))).replace(nthread=nthread)
    runs = paired_runs(w, cfg, repeats, tries)
    every = np.array(runs["every_decision_s"])
    t, bare = np.array(runs["decision_s"]), np.array(runs["bare_s"])
    one, steps = np.array(runs["one_thread_s"]), np.array(runs["steps"])
    mid = int(np.argsort(t)[len(t) // 2])  # the median decision
    serial = serial_step_rate(runs["world"], runs["calls"][mid])
    achieved = float(np.median(steps / t))
    return {
        "decision_median_s": float(np.median(every)),
        "decision_p95_s": float(np.percentile(every, 95)),
        "decision_median_1thread_s": float(np.median(one)), "steps": int(steps[mid]),
        "rollout_calls": len(runs["calls"][mid]), "steps_per_s": achieved,
        "bare_rollout_steps_per_s": float(np.median(steps / bare)),
        "serial_steps_per_s": serial, "efficiency": float(np.median(bare / t)),
        "speedup_vs_serial": achieved / serial,
        "thread_scaling": float(np.median(one / t)), "threads": nthread,
        "peak_rss_mb": peak_rss_mb(), "repeats": repeats, "tries": tries,
        "paired": {k: [float(v) for v in runs[k]]
                   for k in ("decision_s", "bare_s", "one_thread_s", "steps")},
    }


def run_bench(repeats: int = 7, names: list[str] | None = None,
              progress: Callable[[str], None] | None = None, tries: int = 3) -> dict:
    """The default workloads (or the named ones, any `workload` names, in their order):
    {"workloads": {name: figures}, "episodes": {name: modes}, "machine": ...}.
    Raises ValueError for a name `workload` does not know."""
    chosen = [workload(n) for n in names] if names else [*WORKLOADS, *EPISODE_WORKLOADS]
    out: dict = {"workloads": {}, "machine": {"cpus": os.cpu_count(),
                                              "mujoco": mujoco.__version__}, "episodes": {}}
    for w in chosen:
        if progress:
            progress(w.name)
        if isinstance(w, Workload):
            out["workloads"][w.name] = run_workload(w, repeats, tries=tries)
        else:
            out["episodes"][w.name] = run_episode_workload(w)
    return out


def workload_names() -> list[str]:
    """The default workloads' names, decisions and episodes (`tamp bench` alone runs them)."""
    return [w.name for w in WORKLOADS] + [e.name for e in EPISODE_WORKLOADS]


def workload(name: str) -> Workload | EpisodeWorkload:
    """The workload a name gives, for any planner and scenario: planner/scenario/first or
    planner/scenario/warm (a decision on seed 1's scene), episode/planner/scenario (a
    whole episode). A sweep benches its own task's decisions so, since a planner's rate
    differs from task to task (`results/fig8-scale/run.sh`). Raises ValueError, naming
    the patterns, for anything else."""
    parts = name.split("/")
    if len(parts) == 3 and parts[0] == "episode" and parts[1] in PLANNERS \
            and parts[2] in SCENARIOS:
        return EpisodeWorkload(parts[1], parts[2])
    if len(parts) == 3 and parts[0] in PLANNERS and parts[1] in SCENARIOS \
            and parts[2] in ("first", "warm"):
        return Workload(parts[0], parts[1], warm=parts[2] == "warm")
    raise ValueError(
        f"unknown workload {name!r}: PLANNER/SCENARIO/first|warm or episode/PLANNER/SCENARIO"
        f" (planners {', '.join(PLANNERS)}; scenarios {', '.join(SCENARIOS)}); the default"
        f" set: {', '.join(workload_names())}")


def table(result: dict) -> str:
    """The bench result as a Markdown table."""
    out = markdown.table(
        ["workload", "median (s)", "p95 (s)", "steps", "steps/s", "bare rollout steps/s",
         "efficiency", "vs serial", "1→all threads", "peak RSS (MB)"],
        ([name, f"{r['decision_median_s']:.3f}", f"{r['decision_p95_s']:.3f}", f"{r['steps']}",
          f"{r['steps_per_s']:,.0f}", f"{r['bare_rollout_steps_per_s']:,.0f}",
          f"{r['efficiency']:.2f}", f"{r['speedup_vs_serial']:.1f}x",
          f"{r['thread_scaling']:.2f}x", f"{r['peak_rss_mb']:.0f}"]
         for name, r in result["workloads"].items()))
    if result.get("episodes"):
        out += "\n\n" + markdown.table(
            ["episode", "mode", "success", "actions", "total (s)", "robot waits (s)", "waiting",
             "planning work (s)", "steps/decision", "repairs"],
            ([name, mode, f"{r['success']}", f"{r['n_actions']}", f"{r['total_time_s']:.2f}",
              f"{r['planning_time_s']:.2f}", f"{100 * r['waiting_fraction']:.0f}%",
              f"{r['planning_compute_s']:.2f}", f"{r['steps_per_decision']:,.0f}",
              _repairs(r["repairs"])]
             for name, modes in result["episodes"].items() for mode, r in modes.items()))
    return out


def _repairs(counts: dict[str, int]) -> str:
    """The decisions after the first by repair, as shares: "kept 40%, re-evaluated 60%"."""
    later = {k: n for k, n in counts.items() if k != "first"}
    total = sum(later.values())
    return ", ".join(f"{k} {100 * n / total:.0f}%" for k, n in later.items()) if total else "–"
