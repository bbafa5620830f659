"""`tamp`: the command line of the planning core.

    tamp scene --scenario push-high --seed 3        # print a generated scene as YAML
    tamp episode --scenario push-low --planner tampc --uncertainty medium --seed 1 [--json]
                 [--time-limit S] [--time-limit-clock wall|work] [--work-rate R|BENCH.json]
    tamp sweep --scenarios push-low,push-high --planners tampc,uampc,mpc --levels medium \
               --scenes 10 --out runs/study    # resumable; prints a Markdown summary
               [--workers N | --ray local|auto|HOST:PORT [--ray-cpus N]] [--snapshots K]
               [--time-limit-clock wall|work] [--work-rate R|BENCH.json]
    tamp plot DIR                                  # redraw success_rate.png, total_time.png
    tamp bench [--repeats R] [--tries T] [--json]  # decision times vs. the physics limit
    tamp report results/study [--plot]             # a kept study's tables, then adaptivity

Exit status of `episode`: 0 success, 1 failure, 2 bad flag or scene file.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from .cliargs import OneLineParser
from .config import TIME_LIMIT_S, UNCERTAINTY_LEVELS, parse_uncertainty
from .episode import EpisodeResult, run_episode
from .planners import PLANNERS
from .scenarios import SCENARIOS, make_scene
from .scene import Scene, SceneError, load_scene
from .seeds import EVALUATION_FIRST
from .task import config_of
from .workclock import CLOCKS, WALL, WORK


def _seed(text: str) -> int:
    try:
        seed = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text!r}") from None
    if seed < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {seed}")
    return seed


def _uncertainty(text: str) -> float:
    try:
        return parse_uncertainty(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _reality(text: str):
    from .reality import RealityError, load_reality

    try:
        return load_reality(text)
    except RealityError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _work_rate(text: str) -> float | Path:
    """STEPS_PER_S (a finite number > 0) or an existing `tamp bench --json` file."""
    try:
        rate = float(text)
    except ValueError:
        if not Path(text).is_file():
            raise argparse.ArgumentTypeError(
                f"must be physics steps/s > 0 or a bench JSON file, got {text!r}") from None
        return Path(text)
    if not (math.isfinite(rate) and rate > 0):
        raise argparse.ArgumentTypeError(f"must be physics steps/s > 0, got {text}")
    return rate


def _clock_flags(p: argparse.ArgumentParser, where: str) -> None:
    """--time-limit-clock and --work-rate, for `episode` and `sweep`."""
    p.add_argument("--time-limit-clock", choices=CLOCKS, default=None,
                   help="what the time limit counts as planning: wall, the robot's "
                        "wall-clock waits; work, each decision's physics steps at the work "
                        "rate, which load cannot change (default: work where a rate is "
                        f"known, {where}, else wall)")
    p.add_argument("--work-rate", type=_work_rate, metavar="STEPS_PER_S|BENCH.json",
                   help="the work clock's physics steps per second, or a `tamp bench "
                        "--json` file that gives it for the planner, scenario and planning "
                        "threads")


def _setting(text: str) -> tuple[str, object]:
    """NAME=VALUE, a planner setting by its flat name (`PlannerConfig`), checked."""
    import yaml

    from .config import config_from_overrides

    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"must be NAME=VALUE, got {text!r}")
    try:
        parsed = yaml.safe_load(value)
        config_from_overrides({name: parsed})
    except (yaml.YAMLError, ValueError, TypeError) as exc:
        raise argparse.ArgumentTypeError(str(exc).replace("\n", " ")) from None
    return name, parsed


def _parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="tamp", tool="tamp",
                      description="Task-adaptive pushing: planning core commands.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    sc = sub.add_parser("scene", help="print a generated scene as YAML")
    sc.add_argument("--scenario", "--task", dest="scenario", required=True,
                    choices=sorted(SCENARIOS), help="the scene generator (--task: its old name)")
    sc.add_argument("--seed", type=_seed, required=True)
    ep = sub.add_parser("episode", help="run one closed-loop episode in-process")
    ep.add_argument("--scenario", "--task", dest="scenario", required=True,
                    choices=sorted(SCENARIOS), help="the scene generator (--task: its old name)")
    ep.add_argument("--planner", default="tampc", choices=PLANNERS)
    ep.add_argument("--uncertainty", type=_uncertainty, default=UNCERTAINTY_LEVELS["medium"],
                    metavar="none|low|medium|high|B",
                    help="slope b of the noise variance b*||u|| (default: medium = 0.075)")
    ep.add_argument("--seed", type=_seed, default=0, help="scene seed and random streams")
    ep.add_argument("--reality", type=_reality, default=None, metavar="NAME|FILE",
                    help="how the execution world differs from the planner's model: exact "
                         "(default), mild, lab or a YAML file; the planner is not told")
    ep.add_argument("--scene", metavar="FILE", help="a YAML scene instead of the generated one")
    ep.add_argument("--time-limit", type=float, default=TIME_LIMIT_S, metavar="S",
                    help="fail with 'timeout' after S s of planning plus execution (default "
                         "180), planning on --time-limit-clock")
    _clock_flags(ep, "by --work-rate")
    ep.add_argument("--set", type=_setting, action="append", default=[], metavar="NAME=VALUE",
                    help="a planner setting on top of the task's (repeatable): q_samples=10,"
                         " lookahead=false, physics.noise_period=0.1, ...")
    ep.add_argument("--json", action="store_true", help="print one JSON object on one line")
    ep.add_argument("--progress", action="store_true", help="print each action as it runs")
    ep.add_argument("--render", metavar="DIR",
                    help="write PNG snapshots (initial, during, final, a strip) to DIR")
    ep.add_argument("--video", metavar="FILE.mp4",
                    help="write the episode as an MP4 at real-time pace (rendered afterwards)")
    sw = sub.add_parser("sweep", help="run a grid of seeded episodes (resumable)")
    sw.add_argument("--scenarios", "--tasks", dest="scenarios", default="push-low,push-high",
                    type=_names(SCENARIOS), help="scene generators (--tasks: its old name)")
    sw.add_argument("--planners", default=",".join(PLANNERS), type=_names(PLANNERS))
    sw.add_argument("--levels", default="none,low,medium,high", type=_levels)
    sw.add_argument("--scenes", type=int, default=20,
                    help="seeds per cell, from --first-seed on")
    sw.add_argument("--first-seed", type=_seed, default=EVALUATION_FIRST,
                    help=f"the first seed (default {EVALUATION_FIRST}: evaluation seeds; "
                         "tuning seeds are 0-99999)")
    sw.add_argument("--realities", default="exact", type=_realities, metavar="R,...",
                    help="execution-world realities (presets exact, mild, lab or YAML "
                         "files), a sweep axis (default exact)")
    sw.add_argument("--set", type=_setting, action="append", default=[], metavar="NAME=VALUE",
                    help="a planner setting for every episode (repeatable; one --out per "
                         "setting: the records say it, their keys do not)")
    sw.add_argument("--out", required=True, metavar="DIR")
    sw.add_argument("--workers", type=int, default=None,
                    help="episodes at once on this machine (each gets cores/N threads; "
                         "default 1)")
    sw.add_argument("--ray", metavar="ADDRESS",
                    help="run the episodes as Ray tasks (the ray extra): 'local' starts Ray on "
                         "this machine's cores, 'auto' connects to the cluster of RAY_ADDRESS "
                         "or of `ray start` here, HOST:PORT to a cluster's head (every node "
                         "needs the package); the same results file")
    sw.add_argument("--ray-cpus", type=int, default=1, metavar="N",
                    help="with --ray: CPUs each episode asks for and plans on (default 1)")
    sw.add_argument("--snapshots", type=int, default=0, metavar="K",
                    help="render the first K seeds of each task/planner/level run now to "
                         "DIR/snapshots/<task>-<planner>-<level>-<seed>/ (default 0)")
    _clock_flags(sw, "by --work-rate or DIR/bench.json")
    ca = sub.add_parser("calibrate", help="fit the noise slope b of a cell from its recordings")
    ca.add_argument("mcap", nargs="+", metavar="RUN.mcap", help="bringup recordings")
    ca.add_argument("--scene", metavar="FILE",
                    help="their scene (default: RUN.scene.yaml beside each recording)")
    ca.add_argument("--out", metavar="FILE.json",
                    help="write the result here (usable as --uncertainty FILE.json); the plot "
                         "goes beside it as FILE.png (default: calibration.json/.png beside "
                         "the first recording)")
    ca.add_argument("--json", action="store_true", help="print one JSON object on one line")
    ca.add_argument("--seed", type=int, default=0,
                    help="seed of the model's noisy rollouts and of the bootstrap (default 0): "
                         "another seed shows the estimate's Monte Carlo spread")
    pl = sub.add_parser("plot", help="redraw a sweep's figures from DIR/results.jsonl")
    pl.add_argument("dir", metavar="DIR")
    rp = sub.add_parser("report", help="the Markdown tables of a study under results/")
    rp.add_argument("dir", metavar="DIR")
    rp.add_argument("--plot", action="store_true",
                    help="also redraw its figures (Fig. 7's PNGs and adaptivity.png, or "
                         "sensitivity.png)")
    rp.add_argument("--level", metavar="NAME",
                    help="a study's rows of one uncertainty level only (the README's headline)")
    be = sub.add_parser("bench", help="decision times against the physics limit")
    be.add_argument("--repeats", type=int, default=7,
                    help="seeds per workload (decision runs = repeats x tries)")
    be.add_argument("--tries", type=int, default=3,
                    help="readings per seed; the least of each is paired (default 3)")
    be.add_argument("--workloads", type=lambda t: [n for n in t.split(",") if n],
                    help="comma-separated PLANNER/SCENARIO/first|warm or "
                    "episode/PLANNER/SCENARIO names (default: the fixed set)")
    be.add_argument("--json", action="store_true", help="print one JSON object on one line")
    return p


def _bench(args: argparse.Namespace) -> int:
    from . import bench

    for flag in ("repeats", "tries"):
        if getattr(args, flag) < 1:
            print(f"tamp: error: --{flag} must be >= 1", file=sys.stderr)
            return 2
    try:
        [bench.workload(n) for n in args.workloads or []]
    except ValueError as e:
        print(f"tamp: error: {e}", file=sys.stderr)
        return 2
    result = bench.run_bench(args.repeats, args.workloads,
                             None if args.json else lambda n: print(f"  {n} ...", file=sys.stderr),
                             tries=args.tries)
    print(json.dumps(result) if args.json else bench.table(result))
    return 0


def _names(known) -> Callable[[str], list[str]]:
    def parse(text: str) -> list[str]:
        names = [n.strip() for n in text.split(",") if n.strip()]
        bad = [n for n in names if n not in known]
        if bad or not names:
            raise argparse.ArgumentTypeError(
                f"unknown name {bad[0] if bad else text!r}; known: {', '.join(sorted(known))}")
        return names
    return parse


def _checked_list(check: Callable[[str], object], what: str) -> Callable[[str], list[str]]:
    """An argparse type: comma-separated names, each passing check, at least one."""
    def parse(text: str) -> list[str]:
        names = [n.strip() for n in text.split(",") if n.strip()]
        for name in names:
            check(name)
        if not names:
            raise argparse.ArgumentTypeError(f"no {what} given")
        return names
    return parse


_levels = _checked_list(_uncertainty, "uncertainty level")
_realities = _checked_list(_reality, "reality")


def _sweep_flags(args: argparse.Namespace) -> str | None:
    """Why the sweep flags are bad, or None."""
    if args.scenes < 1 or (args.workers is not None and args.workers < 1):
        return "--scenes and --workers must be >= 1"
    if args.ray is not None and args.workers is not None:
        return "--workers is for this machine's pool; with --ray, set --ray-cpus per episode"
    if args.ray_cpus < 1 or args.snapshots < 0:
        return "--ray-cpus must be >= 1 and --snapshots >= 0"
    return None


def _sweep(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from . import records, study

    bad = _sweep_flags(args)
    if bad:
        print(f"tamp: error: {bad}", file=sys.stderr)
        return 2
    out = Path(args.out)
    jobs = study.grid(args.scenarios, args.planners, args.levels, args.scenes, args.first_seed,
                      args.realities, tuple(args.set))
    threads = study.planning_threads(args.workers or 1, args.ray, args.ray_cpus)
    try:
        jobs, walled = study.with_clock(jobs, out, args.time_limit_clock, args.work_rate,
                                        threads)
    except (study.ClockError, ValueError, KeyError, OSError) as exc:
        print(f"tamp: error: time limit clock: {exc}", file=sys.stderr)
        return 2
    if walled:
        source = args.work_rate or out / "bench.json"
        print(f"tamp: warning: no rate in {source} for {', '.join(walled)} at {threads} "
              "thread(s): their time limit reads the wall clock (bench first, tamp bench "
              "--json > DIR/bench.json, or give --work-rate)", file=sys.stderr)
    done = len(jobs) - len({j.key for j in jobs} - {records.key(r) for r in
                                                     records.load_results(out / "results.jsonl")})
    bar = tqdm(total=len(jobs), initial=done, unit="episode", dynamic_ncols=True)
    try:
        for record in study.run_jobs(jobs, out, args.workers or 1, args.ray, args.ray_cpus,
                                     args.snapshots):
            bar.set_postfix_str(f"{record['scenario']} {record['planner']} {record['level']} "
                                f"{record.get('reality', 'exact')} seed {record['scene_seed']}",
                                refresh=False)
            bar.update()
    except study.BackendError as exc:
        bar.leave = False  # the reason alone stays on screen
        bar.close()
        print(f"tamp: error: {exc}", file=sys.stderr)
        return 2
    finally:
        bar.close()
    keys = {j.key for j in jobs}
    records = [r for r in records.load_results(out / "results.jsonl") if records.key(r) in keys]
    rows = study.summarize(records)
    study.write_summary(rows, out / "summary.csv")
    study.plot(rows, out)
    print(study.markdown_table(rows))
    return 0


def _calibrate(args: argparse.Namespace) -> int:
    from . import calibrate

    if any(not p for p in args.mcap):
        print("tamp: error: an empty recording path", file=sys.stderr)
        return 2
    if args.seed < 0:
        print(f"tamp: error: --seed must be >= 0, got {args.seed}", file=sys.stderr)
        return 2
    out = Path(args.out) if args.out else Path(args.mcap[0]).with_name("calibration.json")
    if out.suffix != ".json":
        print(f"tamp: error: --out {out}: must name a .json file", file=sys.stderr)
        return 2
    if not out.parent.is_dir():
        print(f"tamp: error: --out {out}: no folder {out.parent}", file=sys.stderr)
        return 2
    try:
        result = calibrate.calibrate([Path(p) for p in args.mcap],
                                     Path(args.scene) if args.scene else None,
                                     out.with_suffix(".png"), seed=args.seed)
    except calibrate.CalibrationError as exc:
        print(f"tamp: error: {exc}", file=sys.stderr)
        return 2
    calibrate.write(result, out)
    for why in result["skipped"]:
        print(f"tamp: warning: left out {why}", file=sys.stderr)
    if args.json:
        print(json.dumps(result))
    else:
        print(result["verdict"])
        for row in result["by_speed"]:
            print(f"  {row['mean_speed_m_s']:.2f} m/s: {row['n_actions']} actions, "
                  f"b = {row['b']:.3g} [{row['ci95'][0]:.3g}, {row['ci95'][1]:.3g}], "
                  f"scatter {1000 * row['observed_rms_m']:.1f} mm observed, "
                  f"{1000 * row['predicted_rms_m']:.1f} mm predicted")
        print(f"written {out} and {result['plot']}")
    return 0


def _plot(args: argparse.Namespace) -> int:
    from . import records, study

    out = Path(args.dir)
    records = records.load_results(out / "results.jsonl")
    if not records:
        print(f"tamp: error: no results in {out / 'results.jsonl'}", file=sys.stderr)
        return 2
    rows = study.summarize(records)
    study.write_summary(rows, out / "summary.csv")
    for path in study.plot(rows, out):
        print(path)
    return 0


def _report(args: argparse.Namespace) -> int:
    from .report import ReportError, adaptivity_report, plot, report

    try:
        print(report(Path(args.dir), level=args.level))
        section = adaptivity_report(Path(args.dir), level=args.level)
        if section is not None:
            print("\n" + section)
        for path in plot(Path(args.dir)) if args.plot else []:
            print(path)
    except (ReportError, OSError, KeyError, ValueError) as exc:
        print(f"tamp: error: report {args.dir}: {exc}", file=sys.stderr)
        return 2
    return 0


def _summary(r: EpisodeResult) -> str:
    outcome = "SUCCESS" if r.success else f"FAILED ({r.failure})"
    speeds = ", ".join(f"{s:.2f}" for s in r.action_speeds)
    mean_dec = r.planning_time_s / max(1, r.n_actions)
    work = ("" if r.work_total_s is None else
            f"\n  on the work clock ({r.work_rate_steps_per_s:,.0f} steps/s): total "
            f"{r.work_total_s:.2f} s = planning {r.work_total_s - r.execution_time_s:.2f} s "
            f"+ execution")
    return (
        f"{r.scene}: {r.planner} at b={r.uncertainty_b:g}: {outcome}\n"
        f"  {r.n_actions} actions, speeds [{speeds}] m/s\n"
        f"  total {r.total_time_s:.2f} s = planning {r.planning_time_s:.2f} s "
        f"+ execution {r.execution_time_s:.2f} s (mean decision {mean_dec:.3f} s)" + work +
        f"\n  time limit {r.time_limit_s:g} s on the {r.time_limit_clock} clock"
    )


def _load(args: argparse.Namespace) -> Scene:
    scene = load_scene(args.scene) if args.scene else make_scene(args.scenario, args.seed)
    if args.scene:
        scene.meta.setdefault("generator", args.scenario)
    return scene


def _episode(args: argparse.Namespace) -> int:
    try:
        scene = _load(args)
    except (SceneError, OSError) as exc:
        print(f"tamp: error: scene {args.scene}: {exc}", file=sys.stderr)
        return 2

    states = []
    frames: list = []  # (simulated time s, state) every few steps, for --video

    def on_action(i: int, decision, state) -> None:
        states.append(state)
        if args.progress:
            print(f"  action {i}: {decision.speed:.3f} m/s, decided in "
                  f"{decision.decision_time_s:.3f} s", file=sys.stderr, flush=True)

    if not args.time_limit > 0:
        print("tamp: error: --time-limit must be > 0", file=sys.stderr)
        return 2
    if args.video:
        from .render import video_problem

        if problem := video_problem(args.video):
            print(f"tamp: error: --video {args.video}: {problem}", file=sys.stderr)
            return 2
    try:
        cfg = config_of(scene, **dict(args.set))
    except (ValueError, TypeError) as exc:
        print(f"tamp: error: --set: {exc}", file=sys.stderr)
        return 2
    try:
        clock, rate = _episode_clock(args, str(scene.meta.get("generator", args.scenario)), cfg)
    except (ValueError, KeyError, OSError) as exc:
        print(f"tamp: error: --work-rate: {exc}", file=sys.stderr)
        return 2
    result = run_episode(scene, args.planner, args.uncertainty, args.seed, cfg,
                         time_limit_s=args.time_limit, on_action=on_action,
                         reality=args.reality, time_limit_clock=clock, work_rate=rate,
                         on_step=(lambda x: frames.append((float(x[0]), x))) if args.video
                         else None)
    print(json.dumps(result.to_dict()) if args.json else _summary(result))
    if args.render:
        _render(scene, states, result, Path(args.render))
    if args.video:
        from .render import episode_video
        from .world import World

        start = World(scene).get_state()
        n = episode_video(scene, states, result, Path(args.video), [(0.0, start), *frames])
        print(f"video: {args.video} ({n} frames)", file=sys.stderr)
    return 0 if result.success else 1


def _episode_clock(args: argparse.Namespace, scenario: str, cfg) -> tuple[str, float | None]:
    """The episode's time limit clock and work rate (steps/s) from its flags: a bench file's
    rate for the planner, scenario and planning threads. Raises ValueError (no rate where
    one is needed, or a bench file without one) or KeyError (a bench file without its
    fields)."""
    import os

    from .workclock import check, rate_for, rates_of

    rate = args.work_rate
    if isinstance(rate, Path):
        threads = cfg.nthread or os.cpu_count() or 1
        rate = rate_for(rates_of(rate, threads), args.planner, scenario)
        if rate is None:
            raise ValueError(f"{args.work_rate} has no rate for {args.planner} on {scenario} "
                             f"at {threads} thread(s)")
    clock = args.time_limit_clock or (WALL if rate is None else WORK)
    check(clock, rate)
    return clock, rate


def _render(scene: Scene, states: list, result: EpisodeResult, out: Path) -> None:
    from .render import render_episode

    paths = render_episode(scene, states, result.success, result.failure, out)
    print(f"snapshots: {', '.join(str(p) for p in paths)}", file=sys.stderr)


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the `tamp` console script."""
    args = _parser().parse_args(argv)
    if args.command == "scene":
        print(make_scene(args.scenario, args.seed).to_yaml(), end="")
        return 0
    if args.command == "sweep":
        return _sweep(args)
    if args.command == "bench":
        return _bench(args)
    if args.command == "plot":
        return _plot(args)
    if args.command == "report":
        return _report(args)
    if args.command == "calibrate":
        return _calibrate(args)
    return _episode(args)


if __name__ == "__main__":
    sys.exit(main())
