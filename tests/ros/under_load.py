"""The load harness: the ROS and driver tests with a CPU hog on every core beside them.

A lab PC runs Motive, a viewer and a browser beside the stack. This runs the default
suite's ROS and driver test files `--idle` times on the machine as it is, then `--runs`
times with `stress-ng --cpu N` (N = the core count, normal priority) running beside them,
then `--pairs` times two runs of the driver tests at once, 2 s apart, then `--watched` times
loaded again while a live view is watched badly beside them (a sim bringup batch with
`--live`, and a Foxglove client that connects, subscribes to every topic, stops reading for
3 s and drops the connection, over and over), and reports every run's failures and the stop
latencies the tests record
(`record_property`: speedStop after silence, the gripper's hold, the RTDE watchdog after a
driver SIGKILL, the bridge's watchdog, the planner's SIGKILL), idle beside loaded.

Run: .venv/bin/python tests/ros/under_load.py [--runs 5] [--idle 1] [--pairs 1] [--watched 0]
    [--out results/load]
Writes OUT/runs.jsonl (one line per run, appended as each ends) and OUT/summary.md.
Exit 0 when every run passed, 1 when one failed, 2 on bad arguments or no stress-ng.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
FILES = [f"tests/ros/test_{name}.py" for name in ("ur5_driver", "ros_stack", "sim_bridge",
                                                  "recording", "record_replay", "live")]
PAIR_FILES = ["tests/ros/test_ur5_driver.py"]  #: run twice at once by --pairs
PAIR_GAP_S = 2.0  #: the second run of a pair starts this long after the first


def junit_results(path: Path) -> tuple[list[str], dict[str, list[float]], int]:
    """(failed test ids, {figure: [values]}, tests run) from a pytest JUnit XML file."""
    failed, figures, n = [], {}, 0
    for case in ET.parse(path).getroot().iter("testcase"):
        n += 1
        name = f"{case.get('classname')}::{case.get('name')}"
        if case.find("failure") is not None or case.find("error") is not None:
            failed.append(name)
        for prop in case.iter("property"):
            try:
                figures.setdefault(prop.get("name", "?"), []).append(float(prop.get("value")))
            except (TypeError, ValueError):
                pass
    return failed, figures, n


def cpu_times() -> tuple[int, int]:
    """(busy, total) jiffies of all cores since boot (Linux /proc/stat)."""
    fields = [int(v) for v in Path("/proc/stat").read_text().split("\n")[0].split()[1:]]
    idle = fields[3] + fields[4]  # idle + iowait
    return sum(fields) - idle, sum(fields)


def _pytest(files: list[str], xml: Path) -> subprocess.Popen:
    """A pytest run of the default suite's tests of `files`, its report in `xml`."""
    return subprocess.Popen([sys.executable, "-m", "pytest", "-q", "-m", "not slow",
                             "-p", "no:cacheprovider", "-o", "junit_family=xunit1",
                             f"--junitxml={xml}", *files],
                            cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def _result(label: str, hogs: int, proc: subprocess.Popen, out: str, xml: Path, t0: float,
            busy: int) -> dict:
    failed, figures, n = junit_results(xml) if xml.exists() else (["(no report)"], {}, 0)
    if proc.returncode and not failed:
        failed = [f"pytest exit {proc.returncode}: {out[-500:]}"]
    return {"run": label, "hogs": hogs, "tests": n, "failed": failed,
            "wall_s": round(time.monotonic() - t0, 1), "cpu_busy_pct": busy, "figures": figures}


class Watcher:
    """A live view watched badly: a sim bringup batch serving `--live` on a free port, and
    the Foxglove client (tests/ros/live_client) in a loop: connect, subscribe to every
    topic, stop reading, drop the connection 3 s later, again."""

    def __init__(self, tmp: Path) -> None:
        with socket.socket() as sock:
            sock.bind(("127.0.0.1", 0))
            self.port = sock.getsockname()[1]
        self.cycles, self.tmp = 0, tmp
        self._stop = threading.Event()
        self.bringup = subprocess.Popen(
            [sys.executable, str(ROOT / "bringup_scripts" / "bringup.py"), "--scenario",
             "push-high", "--episodes", "200", "--live", str(self.port), "--record",
             str(tmp / "watched.mcap"), "--timeout", "120"], cwd=ROOT,
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._thread.start()

    def _loop(self) -> None:
        client = [shutil.which("node") or "node",
                  str(ROOT / "tests" / "ros" / "live_client" / "client.js"),
                  f"ws://127.0.0.1:{self.port}", str(self.tmp / "client.jsonl"), "--all",
                  "--stuck", "--drop-after", "3", "--deadline", "30"]
        while not self._stop.is_set():
            done = subprocess.run(client, capture_output=True, text=True)
            self.cycles += "dropped" in done.stdout
            self._stop.wait(0.5)

    def close(self) -> dict:
        """Stop both; what the watched side did."""
        self._stop.set()
        self.bringup.send_signal(signal.SIGINT)
        try:
            self.bringup.wait(timeout=60)
        except subprocess.TimeoutExpired:
            self.bringup.kill()
        self._thread.join(timeout=40)
        episodes = len(list(self.tmp.glob("watched-*.mcap")))
        return {"watch_cycles": self.cycles, "watched_episodes": episodes}


def one_run(label: str, hogs: int, files: list[str], watched: bool = False) -> dict:
    """One pytest run of `files`, with `hogs` stress-ng CPU workers beside it (0: none),
    and with `watched` a badly watched live view beside it too (`Watcher`)."""
    tmp = Path(tempfile.mkdtemp())
    xml = tmp / f"{label}.xml"
    stress = (subprocess.Popen(["stress-ng", "--cpu", str(hogs), "--quiet"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
              if hogs else None)
    watcher = Watcher(tmp) if watched else None
    (busy0, total0), t0 = cpu_times(), time.monotonic()
    try:
        proc = _pytest(files, xml)
        out, _ = proc.communicate()
    finally:
        seen = watcher.close() if watcher is not None else {}
        if stress is not None:
            stress.terminate()
            stress.wait(timeout=10)
    busy1, total1 = cpu_times()
    busy = round(100 * (busy1 - busy0) / max(1, total1 - total0))
    return {**_result(label, hogs, proc, out, xml, t0, busy), **seen,
            **({"watched": True} if watched else {})}


def pair_run(label: str, files: list[str], gap_s: float = PAIR_GAP_S) -> list[dict]:
    """Two pytest runs of `files` at once, the second started gap_s after the first (two
    users, or two CI jobs, on one machine: each is the other's load). One record each,
    `hogs` 0 and `pair` set."""
    tmp = Path(tempfile.mkdtemp())
    busy0, total0 = cpu_times()
    procs = []
    for k in range(2):
        if k:
            time.sleep(gap_s)
        procs.append((_pytest(files, tmp / f"{label}-{k}.xml"), time.monotonic()))
    outs = [proc.communicate()[0] for proc, _ in procs]
    busy1, total1 = cpu_times()
    busy = round(100 * (busy1 - busy0) / max(1, total1 - total0))
    return [{**_result(f"{label}-{'ab'[k]}", 0, proc, out, tmp / f"{label}-{k}.xml", t, busy),
             "pair": True} for k, ((proc, t), out) in enumerate(zip(procs, outs, strict=True))]


def kind(run: dict) -> str:
    """idle, loaded (a hog, or the other run of a pair) or watched (loaded, and a live view
    watched badly beside it)."""
    if run.get("watched"):
        return "watched"
    return "loaded" if run["hogs"] or run.get("pair") else "idle"


def summary(runs: list[dict], cores: int) -> str:
    """A Markdown report: each run, then each figure in seconds (a property named *_s)
    by kind of run (median / max, ms)."""
    lines = [f"# The ROS and driver tests under load ({cores} cores)", "",
             "| run | stress-ng --cpu | tests | failed | wall s | CPU busy % |",
             "|---|---|---|---|---|---|"]
    for r in runs:
        hogs = "(the other run of the pair)" if r.get("pair") else r["hogs"]
        if r.get("watched"):
            hogs = (f"{hogs}, and a live view watched badly ({r.get('watch_cycles', 0)} "
                    f"stuck clients dropped, {r.get('watched_episodes', 0)} episodes)")
        lines.append(f"| {r['run']} | {hogs} | {r['tests']} | "
                     f"{', '.join(r['failed']) or 0} | {r['wall_s']} | {r['cpu_busy_pct']} |")
    names = sorted({k for r in runs for k in r["figures"] if k.endswith("_s")})  # seconds
    kinds = [k for k in ("idle", "loaded", "watched") if any(kind(r) == k for r in runs)]
    lines += ["", "| figure (ms) | " + " | ".join(f"{k} median | {k} max | {k} n"
                                                   for k in kinds) + " |",
              "|---|" + "---|" * 3 * len(kinds)]
    for name in names:
        cells = []
        for k in kinds:
            vals = [1000 * v for r in runs if kind(r) == k for v in r["figures"].get(name, [])]
            cells += ([f"{statistics.median(vals):.0f}", f"{max(vals):.0f}", str(len(vals))]
                      if vals else ["-", "-", "0"])
        lines.append(f"| {name} | {' | '.join(cells)} |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=5, help="loaded runs (default 5)")
    ap.add_argument("--idle", type=int, default=1, help="idle runs first (default 1)")
    ap.add_argument("--hogs", type=int, default=os.cpu_count() or 1,
                    help="stress-ng CPU workers (default: one per core)")
    ap.add_argument("--pairs", type=int, default=1,
                    help="then this many pairs of driver test runs at once (default 1)")
    ap.add_argument("--watched", type=int, default=0,
                    help="then this many loaded runs with a live view watched badly beside "
                         "them (default 0)")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "load")
    ap.add_argument("files", nargs="*", default=FILES, help="test files (default: ROS, driver)")
    args = ap.parse_args(argv)
    if min(args.runs, args.idle, args.pairs, args.watched) < 0 or args.hogs < 1:
        ap.error("--runs, --idle, --pairs and --watched must be >= 0 and --hogs >= 1")
    if (args.runs or args.watched) and shutil.which("stress-ng") is None:
        print("under_load: stress-ng is not installed (make load installs it: "
              "apt-get install stress-ng)", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    plan = [(f"idle-{k}", 0) for k in range(args.idle)]
    plan += [(f"loaded-{k}", args.hogs) for k in range(args.runs)]
    plan += [(f"pair-{k}", -1) for k in range(args.pairs)]
    plan += [(f"watched-{k}", -2) for k in range(args.watched)]
    runs = []
    with open(args.out / "runs.jsonl", "a") as log:
        for k, (label, hogs) in enumerate(plan):
            done = (pair_run(label, PAIR_FILES) if hogs == -1
                    else [one_run(label, args.hogs, args.files, watched=True)] if hogs == -2
                    else [one_run(label, hogs, args.files)])
            for run in done:
                runs.append(run)
                log.write(json.dumps(run) + "\n")
                log.flush()
                print(f"[{k + 1}/{len(plan)}] {run['run']}: {run['tests']} tests, "
                      f"{len(run['failed'])} failed {run['failed'] or ''}, {run['wall_s']} s, "
                      f"CPU {run['cpu_busy_pct']}% busy", flush=True)
    report = summary(runs, os.cpu_count() or 1)
    (args.out / "summary.md").write_text(report)
    print(report)
    return 1 if any(r["failed"] for r in runs) else 0


if __name__ == "__main__":
    sys.exit(main())
