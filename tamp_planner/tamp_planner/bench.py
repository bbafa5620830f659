"""`tamp bench`: how fast decisions are, next to what the physics allows on this machine.

For each fixed, seeded workload (a planner's decision on a scene) it reports the median
and 95th-percentile decision time over repeated runs, the physics steps the decision
simulated and the steps per second it achieved. In the same run, on the same model and
thread count, it replays the very rollout calls of the median decision (same initial
states, controls and noise forces) twice more: through bare `mujoco.rollout` calls back
to back (the limit: physics with no planner code around it) and through a serial Python
`mj_step` loop (the naive way, timed on a sample of the rows). Ratios:

  efficiency        = achieved steps/s / bare rollout steps/s   (1.0: no overhead at all)
  speedup_vs_serial = achieved steps/s / serial loop steps/s
  thread_scaling    = decision time on 1 thread / decision time on every core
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

from .config import PlannerConfig, task_config
from .planners import make_planner
from .rollout import Rollouts
from .tasks import make_scene
from .world import World


@dataclass(frozen=True)
class Workload:
    """A planner's decision on a seeded scene; `warm` times the second decision."""

    planner: str
    task: str
    warm: bool = False
    b: float = 0.075
    seed: int = 1

    @property
    def name(self) -> str:
        """e.g. tampc/push-low/first."""
        return f"{self.planner}/{self.task}/{'warm' if self.warm else 'first'}"


WORKLOADS = (
    Workload("tampc", "push-low"), Workload("tampc", "push-low", warm=True),
    Workload("tampc", "push-high"), Workload("tampc", "push-high", warm=True),
    Workload("uampc", "push-high"), Workload("mpc", "push-high"),
    Workload("tampc", "clutter"),
)


Call = tuple[np.ndarray, np.ndarray, int]


def _decision_runs(w: Workload, cfg: PlannerConfig, repeats: int
                   ) -> tuple[list[float], list[int], list[list[Call]], World]:
    """Per repeat: decision wall time (s), physics steps, and the rollout calls made."""
    world = World(make_scene(w.task, w.seed), cfg.physics)
    pool = Rollouts(world, cfg.nthread)
    x0 = world.get_state()
    times, steps, calls = [], [], []
    for r in range(repeats):
        planner = make_planner(w.planner, world, cfg, w.b, np.random.default_rng(r), pool)
        state = x0
        if w.warm:
            first = planner.decide(x0)  # then decide again from one of its outcomes
            state = first.samples[first.chosen, 0]
        before, pool.calls = pool.steps_simulated, []
        decision = planner.decide(state)
        times.append(decision.decision_time_s)
        steps.append(pool.steps_simulated - before)
        calls.append(pool.calls)
        pool.calls = None
    pool.close()
    return times, steps, calls, world


def bare_rollout_time(world: World, nthread: int, calls: list[Call], tries: int = 3) -> float:
    """Wall time (s) of the same rollout calls through bare `mujoco.rollout`, back to back
    (the best of `tries` replays)."""
    model = world.model
    datas = [mujoco.MjData(model) for _ in range(nthread)]
    outputs = [np.empty(c[1].shape[:2] + (world.index.nstate,)) for c in calls]
    with mujoco.rollout.Rollout(nthread=nthread if nthread > 1 else 0) as pool:
        pool.rollout(model, datas, calls[0][0], calls[0][1], control_spec=calls[0][2],
                     state=outputs[0])  # warm up
        best = float("inf")
        for _ in range(tries):
            t0 = time.perf_counter()
            for (x0, ctrl, spec), out in zip(calls, outputs, strict=True):
                pool.rollout(model, datas, x0, ctrl, control_spec=spec, state=out)
            best = min(best, time.perf_counter() - t0)
        return best


def serial_step_rate(world: World, calls: list[Call], rows: int = 4) -> float:
    """Steps per second of a Python mj_step loop over a sample of the calls' rows."""
    model, data = world.model, mujoco.MjData(world.model)
    nu = model.nu
    steps, t0 = 0, time.perf_counter()
    for x0, ctrl, _spec in calls[:rows]:
        mujoco.mj_setState(model, data, x0[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
        for u in ctrl[0]:
            data.ctrl[:] = u[:nu]
            if len(u) > nu:
                data.qfrc_applied[:] = u[nu:]
            mujoco.mj_step(model, data)
        steps += len(ctrl[0])
    return steps / (time.perf_counter() - t0)


def peak_rss_mb() -> float:
    """Peak resident memory of this process so far (MiB)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def run_workload(w: Workload, repeats: int, cfg: PlannerConfig | None = None) -> dict:
    """Every figure of one workload (see the module docstring)."""
    nthread = os.cpu_count() or 1
    cfg = (cfg or task_config(make_scene(w.task, w.seed).task)).replace(nthread=nthread)
    times, steps, calls, world = _decision_runs(w, cfg, repeats)
    times_1 = _decision_runs(w, cfg.replace(nthread=1), repeats)[0]
    mid = int(np.argsort(times)[len(times) // 2])  # the median decision
    bare = bare_rollout_time(world, nthread, calls[mid])
    serial = serial_step_rate(world, calls[mid])
    median = float(np.median(times))
    return {
        "decision_median_s": median, "decision_p95_s": float(np.percentile(times, 95)),
        "decision_median_1thread_s": float(np.median(times_1)), "steps": int(steps[mid]),
        "rollout_calls": len(calls[mid]), "steps_per_s": steps[mid] / times[mid],
        "bare_rollout_steps_per_s": steps[mid] / bare,
        "serial_steps_per_s": serial, "efficiency": bare / times[mid],
        "speedup_vs_serial": steps[mid] / times[mid] / serial,
        "thread_scaling": float(np.median(times_1)) / median, "threads": nthread,
        "peak_rss_mb": peak_rss_mb(), "repeats": repeats,
    }


def run_bench(repeats: int = 7, names: list[str] | None = None,
              progress: Callable[[str], None] | None = None) -> dict:
    """All workloads (or the named ones): {"workloads": {name: figures}, "machine": ...}."""
    out: dict = {"workloads": {}, "machine": {"cpus": os.cpu_count(),
                                              "mujoco": mujoco.__version__}}
    for w in WORKLOADS:
        if names and w.name not in names:
            continue
        if progress:
            progress(w.name)
        out["workloads"][w.name] = run_workload(w, repeats)
    return out


def table(result: dict) -> str:
    """The bench result as a Markdown table."""
    lines = ["| workload | median (s) | p95 (s) | steps | steps/s | bare rollout steps/s | "
             "efficiency | vs serial | 1→all threads | peak RSS (MB) |", "|" + "---|" * 10]
    for name, r in result["workloads"].items():
        lines.append(
            f"| {name} | {r['decision_median_s']:.3f} | {r['decision_p95_s']:.3f} | "
            f"{r['steps']} | {r['steps_per_s']:,.0f} | {r['bare_rollout_steps_per_s']:,.0f} | "
            f"{r['efficiency']:.2f} | {r['speedup_vs_serial']:.1f}x | "
            f"{r['thread_scaling']:.2f}x | {r['peak_rss_mb']:.0f} |")
    return "\n".join(lines)
