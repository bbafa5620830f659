"""`tamp report DIR`: the Markdown tables of a study kept under results/, from its files.

A study directory holds what its run.sh left: results.jsonl.gz (the committed records;
results.jsonl while a sweep still appends to it), commit.txt (the code that produced
them), load.txt (`epoch load1 busy%` every 30 s while it ran) and bench.json (`tamp bench
--json` on the idle machine just before). A directory of setting directories (each with
its results) is a sensitivity study: one row per setting.

Wall-clock waits on a shared machine say how loaded it was. Beside them the report gives
the wait the same work implies at the bench's unloaded throughput: each decision's wait
scaled by (its physics steps / the bench's 1-thread steps per second) / its wall-clock
compute, since the sweeps plan on one thread per episode. Where records say which clock
their time limit read (`tamp_planner.workclock`), a line names it with its timeouts.
"""

from __future__ import annotations

import gzip
import json
import math
from pathlib import Path

import numpy as np

from . import adaptivity, markdown
from .records import Record, cell, parse_records
from .stats import ci95, percent, wilson95
from .study import plot as study_plot
from .study import summarize
from .workclock import WALL, WORK, bench_rates, implied_wait, rate_for

#: a sensitivity study's own order of its settings (directory names, one a line); the
#: settings it does not name come after, by name
ORDER_FILE = "order.txt"


class ReportError(Exception):
    """A directory that holds no study."""


def load_records(d: Path, prefer_live: bool = False) -> list[Record]:
    """The records of study directory d: results.jsonl.gz if committed, else the
    results.jsonl a sweep is writing (a torn last line ignored); prefer_live: the
    results.jsonl first, where one exists (a resumed sweep's is the committed gz and
    more). Raises ReportError."""
    gz, raw = d / "results.jsonl.gz", d / "results.jsonl"
    if raw.exists() and (prefer_live or not gz.exists()):
        return parse_records(raw.read_text())
    if gz.exists():
        return parse_records(gzip.decompress(gz.read_bytes()).decode())
    raise ReportError(f"{d}: no results.jsonl.gz or results.jsonl")


def _has_results(d: Path) -> bool:
    """Whether d holds a study's records (committed or being written)."""
    return (d / "results.jsonl.gz").exists() or (d / "results.jsonl").exists()


LOAD_PERIOD_S = 30  #: s between load.txt samples (results/sweeplib.sh)


def load_line(d: Path) -> str:
    """How loaded the machine was while the study ran, from d/load.txt (its minutes: the
    sampled time, without the gaps between the runs of a sweep resumed in parts)."""
    path = d / "load.txt"
    rows = [line.split() for line in path.read_text().splitlines()] if path.exists() else []
    rows = [r for r in rows if len(r) == 3]
    if not rows:
        return "machine load: not recorded"
    load = np.array([float(r[1]) for r in rows])
    busy = np.array([float(r[2]) for r in rows])
    t = np.array([int(r[0]) for r in rows])
    gaps = np.diff(t)  # a sweep resumed in parts has gaps between its runs: not counted
    minutes = (gaps[gaps <= 2 * LOAD_PERIOD_S].sum() + LOAD_PERIOD_S) / 60
    bench = d / "bench.json"
    cpus = json.loads(bench.read_text())["machine"].get("cpus") if bench.exists() else None
    cores = f" on {cpus} cores" if cpus else ""
    return (f"machine load while it ran ({minutes:.0f} min sampled): 1-min load average "
            f"{load.mean():.1f} (max {load.max():.1f}){cores}, CPU busy {busy.mean():.0f}%; "
            f"the sweep's own episodes count in it")


CLOCK_KEYS = ("time_limit_s", "time_limit_clock", "work_rate_steps_per_s", "failure")


def clock_line(records: list[Record]) -> str | None:
    """Which clock the records' time limits were judged on, with the rate and the timeouts
    of each; None where no record says (all older than the field: the wall clock, which
    the docs' tables say in their text)."""
    if not any("time_limit_clock" in r for r in records):
        return None
    groups: dict[str, list[Record]] = {}
    for r in records:  # a record older than the field, among newer ones: the wall clock
        groups.setdefault(r.get("time_limit_clock", WALL), []).append(r)
    parts = []
    for clock in (WORK, WALL):
        rs = groups.get(clock, [])
        if not rs:
            continue
        timeouts = sum(r.get("failure") == "timeout" for r in rs)
        what = f"{len(rs)} episodes ({timeouts} timeout{'' if timeouts == 1 else 's'})"
        if clock == WORK:
            rates = sorted({r["work_rate_steps_per_s"] for r in rs})
            span = f"{rates[0]:,.0f}" + (f"-{rates[-1]:,.0f}" if len(rates) > 1 else "")
            parts.append(f"the work clock (each decision's physics steps at {span} steps/s) "
                         f"in {what}")
        else:
            parts.append(f"the wall clock (the robot's waits as measured) in {what}")
    limits = sorted({r["time_limit_s"] for r in records if r.get("time_limit_s") is not None})
    limit = f" {'/'.join(f'{x:g}' for x in limits)} s" if limits else ""
    return f"Time limit{limit}, judged on {' and '.join(parts)}."


def _seed_range(records: list[Record]) -> str:
    seeds = sorted({r["seed"] for r in records})
    kinds = sorted({r.get("seeds", "evaluation" if r["seed"] >= 100_000 else "tuning")
                    for r in records})
    return f"{' and '.join(kinds)} seeds {seeds[0]}-{seeds[-1]}"


def _header(d: Path, records: list[Record]) -> str:
    """The first line: episodes, seeds, the commit of a kept sweep (its commit.txt; a sweep
    without one is partial, results/sweeplib.sh) and the machine's load."""
    commit = (f"commit {(d / 'commit.txt').read_text().strip()[:7]}"
              if (d / "commit.txt").exists() else "a partial sweep (no commit.txt yet)")
    return f"{len(records)} episodes, {_seed_range(records)}, {commit}; {load_line(d)}."


def study_table(records: list[Record], rates: dict[str, float]) -> str:
    """One row per scenario, planner and level: success with its 95% Wilson interval, total
    time with its 95% interval, the robot's wait (wall-clock, and at the bench's rate), and
    the total on the work clock (`work_total_s`: execution plus each decision's physics
    steps at the unloaded rate, the same on any load; – where a record lacks it)."""
    several = len({r.get("reality", "exact") for r in records}) > 1
    head = ["scenario", "level (b)", "planner", *(["reality"] if several else []),
            "episodes", "success (95% CI)", "actions", "total time (s, ±95% CI)",
            "robot waited (s)", "at bench rate (s)", "total, work clock (s)",
            "steps/decision (median)"]
    cells: dict = {}  # grouped once, as summarize groups them
    for r in records:
        cells.setdefault(cell(r), []).append(r)
    rows = []
    for row in summarize(records):
        rs = cells[(row["scenario"], row["planner"], row["level"], row["reality"])]
        k, n = sum(r["success"] for r in rs), len(rs)
        lo, hi = wilson95(k, n)
        rate = rate_for(rates, row["planner"], row["scenario"])
        counted = all("decision_steps" in r for r in rs)  # records older than the steps: –
        implied = ("–" if rate is None or not counted
                   else f"{np.mean([implied_wait(r, rate) for r in rs]):.2f}")
        steps = [s for r in rs for s in r.get("decision_steps", [])]
        work = [r.get("work_total_s") for r in rs]
        work_total = "–" if None in work else f"{np.mean(work):.1f}"
        rows.append([row["scenario"], f"{row['level']} ({row['uncertainty_b']:g})",
                     row["planner"], *([Path(row["reality"]).stem] if several else []),
                     f"{n}", f"{percent(k, n)} [{100 * lo:.0f}, {100 * hi:.0f}]",
                     f"{row['mean_actions']:.1f}",
                     f"{row['mean_total_time_s']:.1f} ± {row['total_time_ci95_s']:.1f}",
                     f"{row['mean_planning_time_s']:.2f}", implied, work_total,
                     f"{int(np.median(steps)):,}" if steps else "–"])
    return markdown.table(head, rows)


def _interval(f: adaptivity.Fit | None, i: int) -> str:
    """Coefficient i of a fit with its 95% interval, or – where there is no fit."""
    if f is None:
        return "–"
    lo, hi = f.ci[i]
    return f"{f.coef[i]:.2f} [{lo:.2f}, {hi:.2f}]"


def adaptivity_table(records: list[Record]) -> str:
    """Per scenario, level and planner: the actions and episodes fitted, the slope of speed
    on the margin along the push and on the remaining distance (`adaptivity.fit`), the
    correlation of the two, and the slope on the margin sideways (its own fit), each
    (m/s)/m with its 95% interval; then, where a level and planner have two scenarios or
    more, the same over them pooled (scenario "a+b"); or one line where no record holds
    the geometry."""
    table = adaptivity.action_table(records)
    if not len(table.speed):
        return ("Adaptivity: not recorded (these records predate the per-action margins and "
                "remaining distances, `action_edge_margins_m`).")
    along = adaptivity.fits(table, "along") | adaptivity.fits(table, "along", pooled=True)
    side = adaptivity.fits(table, "side") | adaptivity.fits(table, "side", pooled=True)
    cells = {k: table.group(k) for k in table.groups()} | table.pooled()
    b = {(r["scenario"], r["level"]): r["uncertainty_b"] for r in records}
    for name, level, _ in cells:  # a pooled group's b: its scenarios' at that level
        bs = {b[(s, level)] for s in name.split(adaptivity.POOL_SEP)}
        b[(name, level)] = bs.pop() if len(bs) == 1 else float("nan")
    head = ["scenario", "level (b)", "planner", "actions", "episodes",
            "speed on margin along the push ((m/s)/m, 95% CI)",
            "speed on remaining distance ((m/s)/m, 95% CI)", "r(margin, distance)",
            "speed on margin sideways ((m/s)/m, 95% CI)"]
    rows = []
    for key, f in along.items():
        g = cells[key]
        r = "–" if f is None else f"{f.r:.2f}"
        rows.append([key[0], f"{key[1]} ({b[key[:2]]:g})", key[2], f"{len(g.speed)}",
                     f"{len(set(g.episode))}", _interval(f, 1), _interval(f, 2), r,
                     _interval(side[key], 1)])
    left = sum(not adaptivity.recorded(r) for r in records)
    return (f"Adaptivity: speed = a + b_margin·margin + b_dist·distance per cell, OLS over "
            f"its actions, 95% intervals from {adaptivity.RESAMPLES} bootstrap resamples of "
            f"whole episodes (seed {adaptivity.SEED}); margins to the table's edge, along the "
            f"push and sideways (its own fit); a scenario \"a+b\": the cells of a level "
            f"and planner pooled, where margins differ at the same distance"
            + (f"; {left} episodes without them left out" if left else "") + ".\n\n"
            + markdown.table(head, rows))


def adaptivity_report(d: Path, level: str | None = None) -> str | None:
    """The adaptivity section of study directory d (`adaptivity_table`); None for a
    sensitivity study (its settings' records are not one population)."""
    d = Path(d)
    if not _has_results(d):
        return None
    records = load_records(d)
    if level is not None:
        records = [r for r in records if r["level"] == level]
    return adaptivity_table(records) if records else None


def sensitivity_rows(d: Path) -> list[dict]:
    """Per setting directory of d (in the order of d/ORDER_FILE, then by name): its
    settings, planners and levels and, per scenario, the episodes, successes and total
    times."""
    dirs = [p for p in d.iterdir() if p.is_dir() and _has_results(p)]
    order = (d / ORDER_FILE).read_text().split() if (d / ORDER_FILE).exists() else []
    rank = {name: i for i, name in enumerate(order)}
    dirs.sort(key=lambda p: (rank.get(p.name, len(rank)), p.name))
    rows = []
    for p in dirs:
        records = load_records(p)
        scenarios: dict[str, dict] = {}
        for r in records:
            t = scenarios.setdefault(r["scenario"], {"n": 0, "k": 0, "times": []})
            t["n"] += 1
            t["k"] += int(r["success"])
            t["times"].append(r["total_time_s"])
        settings = records[0].get("settings", {}) if records else {}
        rows.append({"name": p.name, "settings": settings, "scenarios": scenarios,
                     "clocks": [{k: r[k] for k in CLOCK_KEYS if k in r} for r in records],
                     "planners": {r["planner"] for r in records},
                     "levels": {r["level"] for r in records},
                     "seeds": _seed_range(records) if records else "no seeds"})
    return rows


def _what(rows: list[dict]) -> str:
    """What a sensitivity study varied the settings of, from its records ('TAMPC at
    medium')."""
    planners = sorted({p for r in rows for p in r["planners"]})
    levels = sorted({lv for r in rows for lv in r["levels"]})
    return f"{', '.join(p.upper() for p in planners)} at {', '.join(levels)}"


def sensitivity_table(rows: list[dict]) -> str:
    """One row per setting: success (95% CI) and mean total time (±95% CI) per scenario."""
    scenarios = sorted({t for r in rows for t in r["scenarios"]})
    head = ["setting", *(f"{t} {what}" for t in scenarios
                         for what in ("success (95% CI)", "total time (s)"))]
    lines = []
    for r in rows:
        changed = ", ".join(f"{k}={v}" for k, v in r["settings"].items())
        cells = [f"{r['name']} (`{changed}`)" if changed else r["name"]]
        for t in scenarios:
            c = r["scenarios"].get(t)
            if c is None:
                cells += ["–", "–"]
                continue
            lo, hi = wilson95(c["k"], c["n"])
            times = np.array(c["times"])
            cells += [f"{c['k']}/{c['n']} [{100 * lo:.0f}, {100 * hi:.0f}]%",
                      f"{times.mean():.1f} ± {ci95(times):.1f}"]
        lines.append(cells)
    return markdown.table(head, lines)


def plot_sensitivity(rows: list[dict], out: Path) -> Path:
    """sensitivity.png: success and total time per setting, one panel pair per scenario."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scenarios = sorted({t for r in rows for t in r["scenarios"]})
    fig, axes = plt.subplots(2, len(scenarios), figsize=(6 * len(scenarios), 6.5), squeeze=False,
                             sharex=True)
    names = [r["name"] for r in rows]
    x = np.arange(len(rows))
    for j, scenario in enumerate(scenarios):
        cells = [r["scenarios"].get(scenario, {"n": 0, "k": 0, "times": []}) for r in rows]
        rate = [100 * c["k"] / c["n"] if c["n"] else math.nan for c in cells]
        ci = [wilson95(c["k"], c["n"]) for c in cells]
        below = [max(0.0, v - 100 * lo) for v, (lo, _) in zip(rate, ci, strict=True)]
        above = [max(0.0, 100 * hi - v) for v, (_, hi) in zip(rate, ci, strict=True)]
        axes[0, j].errorbar(x, rate, yerr=[below, above], fmt="o", capsize=3)
        times = [np.array(c["times"]) for c in cells]
        mean = [t.mean() if len(t) else math.nan for t in times]
        err = [ci95(t) for t in times]
        axes[1, j].errorbar(x, mean, yerr=err, fmt="o", capsize=3, color="tab:orange")
        axes[0, j].set_title(f"{scenario}: {_what(rows)}")
        axes[0, j].set_ylabel("success rate (%)")
        axes[1, j].set_ylabel("total time (s)")
        for ax in axes[:, j]:
            ax.axvline(0, color="grey", alpha=0.3)
            ax.grid(alpha=0.3)
        axes[1, j].set_xticks(x, names, rotation=45, ha="right")
    fig.tight_layout()
    path = out / "sensitivity.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def plot(d: Path) -> list[Path]:
    """Redraw a study's figures into d: Fig. 7's success_rate.png and total_time.png (and
    adaptivity.png where its records hold the per-action geometry), or a sensitivity
    study's sensitivity.png. Raises ReportError if d holds no study."""
    d = Path(d)
    if _has_results(d):
        records = load_records(d)
        extra = adaptivity.plot(records, d)
        return study_plot(summarize(records), d) + ([extra] if extra else [])
    rows = sensitivity_rows(d) if d.is_dir() else []
    if not rows:
        raise ReportError(f"{d}: no results.jsonl(.gz), here or in a setting directory")
    return [plot_sensitivity(rows, d)]


def report(d: Path, level: str | None = None) -> str:
    """The Markdown a study directory's files give (deterministic: the docs paste it);
    level: a study's records of that uncertainty level only."""
    d = Path(d)
    if not d.is_dir():
        raise ReportError(f"{d}: not a directory")
    if _has_results(d):
        records = load_records(d)
        if level is not None:
            records = [r for r in records if r["level"] == level]
        if not records:
            raise ReportError(f"{d}: no records" + (f" at level {level}" if level else ""))
        clock = clock_line(records)
        return (_header(d, records) + (f"\n\n{clock}" if clock else "") + "\n\n"
                + study_table(records, bench_rates(d)))
    rows = sensitivity_rows(d)
    if not rows:
        raise ReportError(f"{d}: no results.jsonl(.gz), here or in a setting directory")
    seeds = sorted({r["seeds"] for r in rows})
    commits = sorted({(p / "commit.txt").read_text().strip()[:7] for p in d.iterdir()
                      if (p / "commit.txt").exists()}) or ["?"]
    clock = clock_line([c for r in rows for c in r["clocks"]])
    return (f"{len(rows)} settings, {_what(rows)}, {'; '.join(seeds)}, commit "
            f"{', '.join(commits)}; {load_line(d)}."
            + (f"\n\n{clock}" if clock else "") + "\n\n" + sensitivity_table(rows))


__all__ = ["ReportError", "adaptivity_report", "adaptivity_table", "bench_rates", "clock_line",
           "implied_wait", "load_records", "plot", "plot_sensitivity", "rate_for", "report",
           "sensitivity_rows", "sensitivity_table", "study_table"]
