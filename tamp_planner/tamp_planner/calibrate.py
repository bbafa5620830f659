"""`tamp calibrate`: the noise slope b of a cell, from its own recordings.

Per executed action of a recording (on the cell's clock, `_cell_clock`): the target's rest
pose before it, the gripper's motion as the robot reported it (turned into the commands
that reproduce it), and the rest pose after. The planning world predicts the action
deterministically (the residual r, (2,) m) and with noisy rollouts on the objects only at
each slope of SCATTER_B (the model's scatter S(b) about that prediction, interpolated in
b). The model says
r ~ N(0, S(b) + R), R the motion-capture noise of the rest poses; b maximizes that
likelihood over all actions, its 95% interval joins the profile and bootstrap intervals,
and a fit per speed bin gives the verdict. Actions that leave the table are left out.
Why each of these readings: docs/calibration.md ("How `tamp calibrate` reads the
recordings")."""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .config import UNCERTAINTY_LEVELS, PlannerConfig
from .recording import Recording
from .rollout import Rollouts
from .scene import Scene, SceneError, load_scene
from .task import config_of
from .world import NU, World, quat_yaw

#: slopes at which the model's scatter is simulated (b beyond the last: extrapolated)
SCATTER_B = (0.025, 0.05, 0.1, 0.2, 0.4)
K_ROLLOUTS = 64  #: noisy rollouts per action and slope. chosen: S within about 18%
BOOTSTRAP = 1000  #: resamples of the actions for the interval
#: the slopes searched: up to the last simulated one (interpolation keeps S(b) a covariance)
B_GRID = np.concatenate([[0.0], np.geomspace(1e-4, SCATTER_B[-1], 3000)])
REST_AVERAGE_S = 0.1  #: the rest poses are averaged over this long before a decision (s)
CI_DROP = 1.92  #: half the 95% chi-square(1) quantile
SPEED_BINS = (0.0, 0.1, 0.2, 0.4, math.inf)  #: m/s, for the verdict and the plot
_MAGIC = b"\x89MCAP0\r\n"


class CalibrationError(ValueError):
    """A recording cannot be used (not MCAP, no executed action, another scene)."""


@dataclass
class Run:
    """What one recording holds: time series by topic (the cell's time s, values; while
    `read_run` reads, a pose or finger reading carries its header stamp third)."""

    path: Path
    poses: dict[str, list[tuple[float, np.ndarray]]] = field(default_factory=dict)
    fingers: list[tuple[float, float]] = field(default_factory=list)
    commands: list[tuple[float, np.ndarray]] = field(default_factory=list)
    plans: list[float] = field(default_factory=list)
    end: float | None = None  #: the first final /tamp/status (s)


@dataclass(frozen=True)
class Action:
    """One executed action: the target's residual r (2,) (m), the model's scatter S
    (len(SCATTER_B), 2, 2) (m^2) at each slope of SCATTER_B, the motion-capture noise R
    (2, 2) (m^2) of its two averaged rest poses, and the mean speed (m/s) of its moving
    commands."""

    residual: np.ndarray
    model: np.ndarray
    noise: np.ndarray
    speed: float


def read_run(path: Path, bodies: list[str]) -> Run:
    """The poses of `bodies` and of the tool, the fingers, the commands, the decisions and
    the end of a recording (an MCAP file: `_scene_of` checks), up to where it ends; its
    times on the cell's clock (`_cell_clock`). A pose or finger reading is placed at its
    header stamp (its capture time, on the cell's clock) where it has one: the log time is
    when the recorder received it, a few ms later and jittered, and a tool path
    differentiated on log times moves in bursts (its fastest speed a median 1.9x the
    fastest command in the bringup recordings of results/calibration, 1.5x on stamps:
    `results/calibration/pose_clock.py`), which the model's rollouts replay."""
    run = Run(path)
    topics = {f"/optitrack/{b}/pose": b for b in bodies} | {"/ur5/tool_pose": "tool"}
    clock: list[tuple[float, float]] = []
    for topic, log_time, msg in Recording(path).messages():  # up to where it ends
        if topic == "/clock":
            clock.append((log_time * 1e-9, msg.clock.sec + msg.clock.nanosec * 1e-9))
        else:
            _add(run, topic, log_time * 1e-9, msg, topics)
    since, to_cell = _cell_clock(clock)
    for series in (run.fingers, run.commands, *run.poses.values()):
        series[:] = _on_cell_clock([item for item in series if item[0] >= since], to_cell)
    run.plans = sorted(to_cell(t) for t in run.plans if t >= since)
    run.end = None if run.end is None or run.end < since else to_cell(run.end)
    return run


def _cell_clock(clock: list[tuple[float, float]]) -> tuple[float, Callable[[float], float]]:
    """(since, to_cell): log time (s) -> the cell's time (s), valid from log time since.
    The identity for a cell in real time. For a sim bridge off real time (it publishes
    /clock: (log time, clock) pairs here), its sim time, interpolated between /clock
    messages and extended at the run's rate beyond them: the physics of an action happens
    in sim time, and 0.5 s of it may be 0.17 s of the recorder's wall clock. A clock that
    goes back (the bridge reset for this episode of a batch) starts the episode: since is
    then the log time of the reset, and what came before it was the last episode's."""
    if len(clock) < 2:
        return -math.inf, lambda t: t
    log, sim = (np.array(v) for v in zip(*sorted(clock), strict=True))
    back = np.flatnonzero(np.diff(sim) < 0.0)
    since = -math.inf
    if back.size:
        start = back[-1] + 1
        since, log, sim = float(log[start]), log[start:], sim[start:]
    rate = (sim[-1] - sim[0]) / max(log[-1] - log[0], 1e-9) if len(log) > 1 else 1.0

    def to_cell(t: float) -> float:
        if t < log[0]:
            return float(sim[0] + rate * (t - log[0]))
        if t > log[-1]:
            return float(sim[-1] + rate * (t - log[-1]))
        return float(np.interp(t, log, sim))

    return since, to_cell


STAMP_CLOCK_S = 0.5  #: stamps further than this from the log times (median): another clock (s)


def _on_cell_clock(series: list[tuple], to_cell: Callable[[float], float]
                   ) -> list[tuple[float, object]]:
    """(log time, value[, stamp]) readings -> (the cell's time, value), in time order: at
    the stamps where every reading has one on the cell's clock (within STAMP_CLOCK_S of its
    log time, median), else at the log times."""
    cell = [to_cell(item[0]) for item in series]
    stamps = [item[2] if len(item) > 2 else 0.0 for item in series]
    if series and min(stamps) > 0.0 and abs(float(np.median(
            np.subtract(stamps, cell)))) <= STAMP_CLOCK_S:
        cell = stamps
    return sorted(((t, item[1]) for t, item in zip(cell, series, strict=True)),
                  key=lambda item: item[0])


def _stamp(msg) -> float:
    """A message's header stamp (s); 0 where it has none or it is unset."""
    header = getattr(msg, "header", None)
    return 0.0 if header is None else header.stamp.sec + header.stamp.nanosec * 1e-9


def _add(run: Run, topic: str, t: float, msg, topics: dict[str, str]) -> None:
    """Store msg (log time t, s) in run: a pose or finger reading as (t, value, stamp)."""
    if topic in topics:
        p, q = msg.pose.position, msg.pose.orientation
        run.poses.setdefault(topics[topic], []).append(
            (t, np.array([p.x, p.y, float(quat_yaw(np.array([q.w, q.x, q.y, q.z])))]),
             _stamp(msg)))
    elif topic == "/ur5/joint_states" and "fingers" in msg.name:
        run.fingers.append((t, float(msg.position[list(msg.name).index("fingers")]), _stamp(msg)))
    elif topic == "/tamp/cmd_vel":
        v = msg.twist
        run.commands.append((t, np.array([v.linear.x, v.linear.y, v.angular.z])))
    elif topic == "/tamp/plan":
        run.plans.append(t)
    elif topic == "/tamp/status" and run.end is None:
        if any(s.name == "tamp_planner" and s.message in ("success", "failed")
               for s in msg.status):
            run.end = t


def _rest_pose(series: list[tuple[float, np.ndarray]], t: float) -> tuple[np.ndarray, np.ndarray]:
    """The mean pose over REST_AVERAGE_S before t, and its samples' variance (x, y)."""
    window = [v for s, v in series if t - REST_AVERAGE_S <= s <= t]
    if not window:
        window = [v for s, v in series if s <= t][-1:] or [series[0][1]]
    arr = np.array(window)
    var = arr[:, :2].var(axis=0, ddof=1) / len(arr) if len(arr) > 1 else np.zeros(2)
    return arr.mean(axis=0), var


def _controls(run: Run, t0: float, t1: float, h: float) -> np.ndarray:
    """(T, NU) velocity commands on a physics grid of h (s) from t0 to t1 that move the
    gripper as the recorded tool pose and fingers moved (finite differences of their
    interpolated series): what the arm really did, with its latency, its controller's lag
    and an execution side that fell behind real time."""
    grid = t0 + h * np.arange(max(1, round((t1 - t0) / h)) + 1)
    tool = run.poses["tool"]
    times = np.array([t for t, _ in tool])
    values = np.array([v for _, v in tool])
    values[:, 2] = np.unwrap(values[:, 2])
    path = np.stack([np.interp(grid, times, values[:, i]) for i in range(3)], axis=1)
    ctrl = np.zeros((len(grid) - 1, NU))
    ctrl[:, :3] = np.diff(path, axis=0) / h
    if run.fingers:
        ft = np.array([t for t, _ in run.fingers])
        ctrl[:, 3] = np.diff(np.interp(grid, ft, [v for _, v in run.fingers])) / h
    return ctrl


def check_scene(run: Run, scene: Scene, tolerance_m: float = 0.03) -> None:
    """Raise CalibrationError unless the recording shows the scene's bodies starting near
    the scene's start poses."""
    if not run.poses.get("tool"):
        raise CalibrationError(f"{run.path}: no /ur5/tool_pose: not a recording of the stack")
    for obj in scene.objects:
        series = run.poses.get(obj.name)
        if not series:
            raise CalibrationError(f"{run.path}: no poses of {obj.name!r}: a recording of "
                                   f"another scene than {scene.name}?")
        start = series[0][1][:2]
        if np.hypot(*(start - np.array(obj.pose[:2]))) > tolerance_m:
            raise CalibrationError(
                f"{run.path}: {obj.name} starts at ({start[0]:.3f}, {start[1]:.3f}), not at "
                f"its pose in scene {scene.name} ({obj.pose[0]:.3f}, {obj.pose[1]:.3f})")


def executed(run: Run) -> list[tuple[float, float, list[np.ndarray]]]:
    """The executed actions of a run: (t0, t1, its moving commands (3,)) from each decision
    to the next (or to the end), for those with a moving command and an end."""
    ends = [*run.plans[1:], run.end if run.end is not None else math.inf][: len(run.plans)]
    out = []
    for t0, t1 in zip(run.plans, ends, strict=True):
        moving = [v for t, v in run.commands if t0 <= t < t1 and np.any(v != 0.0)]
        if moving and math.isfinite(t1):
            out.append((t0, t1, moving))
    return out


def actions_of(run: Run, scene: Scene, cfg: PlannerConfig, pool: Rollouts,
               rng: np.random.Generator) -> list[Action]:
    """Every executed action of a run with its residual and the model's scatter."""
    world, h = pool.world, cfg.physics.timestep
    out = []
    for t0, t1, moving in executed(run):
        before = [_rest_pose(run.poses[o.name], t0)[0] for o in scene.objects]
        tool, _ = _rest_pose(run.poses["tool"], t0)
        finger = next((v for t, v in reversed(run.fingers) if t <= t0), scene.gripper.opening)
        x0 = world.with_poses(world.get_state(), np.array(before), [*tool, finger])
        ctrl = _controls(run, t0, t1, h)
        predicted = pool.run(x0, ctrl[None])[0, -1]
        target = world.target_index
        after, var = _rest_pose(run.poses[scene.objects[target].name], t1)
        _, var0 = _rest_pose(run.poses[scene.objects[target].name], t0)
        if not (_on_table(world, predicted[None])[0] and _on_table_xy(world, after[None, :2])[0]):
            continue  # a drop, observed or predicted: the scatter's law is not Eq. 11's there
        seed = int(rng.integers(2**63))  # common random numbers across the slopes
        centre = world.object_positions(predicted)[target, :2]
        model = np.array([_scatter(world, pool.run(
            x0, np.broadcast_to(ctrl, (K_ROLLOUTS, *ctrl.shape)), b,
            np.random.default_rng(seed))[:, -1], centre) for b in SCATTER_B])
        if np.isnan(model).any():
            continue
        residual = after[:2] - centre
        speed = float(np.mean([np.linalg.norm(v[:2]) for v in moving]))
        out.append(Action(residual, model, np.diag(var + var0), speed))
    return out


def model_cov(a: Action, b: np.ndarray) -> np.ndarray:
    """(len(b), 2, 2) the model's scatter of an action at each slope in b, plus R: the
    size of S (its trace) interpolated log-log between the simulated slopes (a power law
    below the first), its shape the mean of the simulated shapes. Piecewise-linear S(b)
    made kinks in the likelihood and intervals too narrow."""
    traces = np.trace(a.model, axis1=1, axis2=2)
    if not np.all(traces > 0):
        return np.broadcast_to(a.noise + 1e-12 * np.eye(2), (len(b), 2, 2)).copy()
    shape = (a.model / traces[:, None, None]).mean(axis=0)
    lk, lt = np.log(SCATTER_B), np.log(traces)
    lb = np.log(np.maximum(b, 1e-12))
    slope0 = max((lt[1] - lt[0]) / (lk[1] - lk[0]), 0.5)
    size = np.exp(np.where(lb < lk[0], lt[0] + slope0 * (lb - lk[0]), np.interp(lb, lk, lt)))
    size = np.where(b > 0, size, 0.0)
    return size[:, None, None] * shape[None] + a.noise[None] + 1e-12 * np.eye(2)


def _on_table_xy(world: World, xy: np.ndarray) -> np.ndarray:
    """(n,) whether target positions (n, 2) (m) are on the table top."""
    return world.scene.table.distance_outside(xy) <= 0.0


def _on_table(world: World, states: np.ndarray) -> np.ndarray:
    """(n,) whether the target of states (n, nstate) is on the table and has not fallen."""
    pos = world.object_positions(states)[:, world.target_index]
    rest = world.rest_z[world.target_index]
    return _on_table_xy(world, pos[:, :2]) & (pos[:, 2] > rest - 0.02)


def _scatter(world: World, states: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """(2, 2) second moment (m^2) of the target's x, y about centre (2,) (m, the
    deterministic prediction) over the noisy outcomes that keep it on the table (NaN if
    fewer than half do: a sample that falls off drifts without end and would swamp it).
    About the prediction, not the samples' own mean: the residual is measured from the
    prediction, and noise also shifts the mean outcome (one 0.4 m/s push on push-high ends
    5 cm further along at b = 0.1), so a covariance about the mean left that shift to b."""
    kept = states[_on_table(world, states)]
    if len(kept) < len(states) / 2:
        return np.full((2, 2), np.nan)
    d = world.object_positions(kept)[:, world.target_index, :2] - centre
    return d.T @ d / len(d)


def loglik(actions: list[Action], b: np.ndarray) -> np.ndarray:
    """(len(actions), len(b)) log-likelihood of each action's residual for each slope."""
    out = np.empty((len(actions), len(b)))
    for k, a in enumerate(actions):
        cov = model_cov(a, b)
        inv = np.linalg.inv(cov)
        quad = np.einsum("i,bij,j->b", a.residual, inv, a.residual)
        out[k] = -0.5 * (quad + np.log(np.linalg.det(cov)))
    return out


def fit(actions: list[Action], seed: int = 0) -> tuple[float, tuple[float, float]]:
    """(b, (low, high)): the maximum-likelihood slope and its 95% interval (the profile
    interval joined with the bootstrap percentile interval over the actions)."""
    per_action = loglik(actions, B_GRID)
    ll = per_action.sum(axis=0)
    best = int(np.argmax(ll))
    inside = B_GRID[ll >= ll[best] - CI_DROP]
    rng = np.random.default_rng(seed)
    picks = rng.integers(len(actions), size=(BOOTSTRAP, len(actions)))
    boot = B_GRID[np.argmax(per_action[picks].sum(axis=1), axis=1)]
    low, high = np.percentile(boot, [2.5, 97.5])
    return float(B_GRID[best]), (float(min(inside.min(), low)), float(max(inside.max(), high)))


def nearest_level(b: float) -> str:
    """The named uncertainty level closest to b."""
    return min(UNCERTAINTY_LEVELS, key=lambda name: abs(UNCERTAINTY_LEVELS[name] - b))


def by_speed(actions: list[Action], b: float) -> list[dict]:
    """Per speed bin with actions: the speed range (m/s), the actions, b fitted on them
    with its interval, and the observed against the predicted RMS scatter (m) at b."""
    rows = []
    for low, high in zip(SPEED_BINS[:-1], SPEED_BINS[1:], strict=True):
        group = [a for a in actions if low <= a.speed < high]
        if not group:
            continue
        b_bin, ci = fit(group)
        observed = math.sqrt(np.mean([a.residual @ a.residual for a in group]))
        predicted = math.sqrt(np.mean([np.trace(model_cov(a, np.array([b]))[0])
                                       for a in group]))
        rows.append({"speed_m_s": [low, high if math.isfinite(high) else None],
                     "n_actions": len(group), "b": b_bin, "ci95": list(ci),
                     "mean_speed_m_s": float(np.mean([a.speed for a in group])),
                     "observed_rms_m": observed, "predicted_rms_m": predicted})
    return rows


def verdict(b: float, ci: tuple[float, float], bins: list[dict]) -> str:
    """A plain-words judgement of how well b * ||u|| explains the scatter."""
    off = [r for r in bins if not r["ci95"][0] <= b <= r["ci95"][1]]
    head = (f"b = {b:.3g} (95% interval {ci[0]:.3g} to {ci[1]:.3g}), nearest level "
            f"{nearest_level(b)}.")
    if len(bins) < 2:
        return head + " Too few speeds to say whether the scatter grows with ||u||."
    if not off:
        return head + (" The model fits: fitted per speed, b agrees at every speed, so "
                       "the scatter grows with ||u|| as b * ||u|| says.")
    more = [r for r in off if r["b"] > b]
    words = "; ".join(f"{r['mean_speed_m_s']:.2f} m/s scatters "
                      f"{'more' if r in more else 'less'} (b = {r['b']:.3g})" for r in off)
    return head + (f" The model fits only roughly: {words} than b * ||u|| predicts, so the "
                   "scatter does not grow with ||u|| as the model says.")


def plot(actions: list[Action], b: float, bins: list[dict], path: Path) -> Path:
    """Observed |r| per action and the binned RMS, against the model's at b, by speed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4))
    speeds = [a.speed for a in actions]
    ax.scatter(speeds, [1000 * math.sqrt(a.residual @ a.residual) for a in actions], s=10,
               alpha=0.5, color="grey", label="observed |r|, each action")
    mid = [r["mean_speed_m_s"] for r in bins]
    ax.plot(mid, [1000 * r["observed_rms_m"] for r in bins], "o-", label="observed RMS")
    ax.plot(mid, [1000 * r["predicted_rms_m"] for r in bins], "s--",
            label=f"model RMS at b = {b:.3g}")
    ax.set_xlabel("action speed ||u|| (m/s)")
    ax.set_ylabel("target's scatter (mm)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def calibrate(paths: list[Path], scene_file: Path | None = None, plot_path: Path | None = None,
              seed: int = 0) -> dict:
    """The calibration of `paths` (bringup MCAPs of one scene or of scenes beside them as
    RUN.scene.yaml): b, its interval, the per-speed fit, the verdict, the plot's path, and
    `skipped`: the recordings that hold no action to fit, each with why. One of those does
    not fail the batch (a one-push episode whose push the model's scatter drops at high
    b, say); a batch with no action to fit at all raises CalibrationError."""
    actions: list[Action] = []
    skipped: list[str] = []
    rng = np.random.default_rng(seed)
    for path in paths:
        scene = _scene_of(path, scene_file)
        cfg = config_of(scene, nthread=None)
        run = read_run(path, [o.name for o in scene.objects])
        check_scene(run, scene)
        pool = Rollouts(World(scene, cfg.physics), cfg.nthread, gripper_noise=False)
        try:
            found = actions_of(run, scene, cfg, pool, rng)
        finally:
            pool.close()
        if not found:
            skipped.append(f"{path}: {_why_none(run)}")
        actions += found
    if not actions:
        raise CalibrationError(skipped[0] if len(skipped) == 1 else
                               f"no action to fit in any of {len(paths)} recordings "
                               f"(first: {skipped[0]})")
    b, ci = fit(actions)
    bins = by_speed(actions, b)
    out = {"b": b, "ci95": list(ci), "n_actions": len(actions), "level": nearest_level(b),
           "verdict": verdict(b, ci, bins), "by_speed": bins,
           "files": [str(p) for p in paths], "skipped": skipped}
    if plot_path is not None:
        out["plot"] = str(plot(actions, b, bins, plot_path))
    return out


def _why_none(run: Run) -> str:
    """Why a recording gave no action to fit."""
    n = len(executed(run))
    if not n:
        return "no executed action (no /tamp/plan followed by moving /tamp/cmd_vel and a rest)"
    return (f"its {n} executed action{'s' * (n != 1)} left the table, observed "
            "or in most of the model's noisy rollouts")


def _scene_of(path: Path, scene_file: Path | None) -> Scene:
    """The scene of a recording: --scene, or RUN.scene.yaml beside it (bringup's)."""
    if not path.is_file():
        raise CalibrationError(f"{path}: no such file")
    with path.open("rb") as f:
        if f.read(8) != _MAGIC:
            raise CalibrationError(f"{path}: not an MCAP file")
    scene_path = scene_file or path.with_suffix(".scene.yaml")
    try:
        return load_scene(scene_path)
    except (SceneError, OSError) as exc:
        raise CalibrationError(f"{path}: its scene {scene_path}: {exc}") from None


def write(result: dict, path: Path) -> None:
    """The result as JSON: `--uncertainty FILE` of tamp episode, sweep, the node, bringup."""
    path.write_text(json.dumps(result, indent=1) + "\n")
