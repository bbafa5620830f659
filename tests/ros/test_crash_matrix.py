"""The crash matrix, simulated cell: kill each process of a running bringup in turn (the
recorder, the sim bridge, the planner), mid-push and while the objects settle, with
SIGKILL and SIGTERM. Every time the gripper is still within 0.2 s (or gone, with the
bridge), bringup exits 3 naming what died, and the MCAP up to the fault decodes. The UR5
driver's cases are in test_ur5_driver.py (they need its fakes); a full disk under the
recorder is here too.

Four cases run in the default suite; the rest are marked slow (`make test-slow`).
`record_property` keeps each case's figures for the table in docs/ros.md.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
from sensor_msgs.msg import JointState

from crash import NAMED, SIGNALS, STILL, child_pid, decode, planar_speed, still_from, wait_phase
from rostools import Probe, bringup_domain, ros_env
from tamp_planner.ros import interface

ROOT = Path(__file__).resolve().parents[2]
BRINGUP = [sys.executable, str(ROOT / "bringup_scripts" / "bringup.py")]
#: push-high seed 1 (a tuning seed): about five actions, so there is a settling phase
#: mid-run (a one-action push-low episode can end before any)
RUN = ["--scenario", "push-high", "--seed", "1", "--planner", "tampc"]
DEFAULT = {("recorder", "push", "KILL"), ("bridge", "push", "TERM"),
           ("planner", "settle", "KILL"), ("planner", "push", "TERM")}
CASES = [pytest.param(v, w, s, marks=() if (v, w, s) in DEFAULT else pytest.mark.slow,
                      id=f"{v}-{w}-SIG{s}")
         for v in ("recorder", "bridge", "planner") for w in ("push", "settle")
         for s in ("KILL", "TERM")]


def _speeds(probe: Probe) -> list[tuple[float, float]]:
    return [(t, planar_speed(m.velocity)) for t, m in probe.messages(interface.JOINT_STATES)]


def _latest(probe: Probe) -> float | None:
    got = probe.messages(interface.JOINT_STATES)
    return planar_speed(got[-1][1].velocity) if got else None


def _wait_kill_point(probe: Probe, mcap: Path, victim: str, when: str) -> None:
    """Wait for the phase `when`. A recorder is killed only once its file holds the
    planner's status (a SIGKILL keeps what it has flushed, every 0.5 s): with the first
    decision begun while the stack starts, the first push can begin before that."""
    deadline = time.monotonic() + 60
    while victim == "recorder" and not (mcap.exists() and decode(mcap)[0][interface.STATUS]):
        assert time.monotonic() < deadline, "the recording never held the planner's status"
        time.sleep(0.05)
    wait_phase(lambda: _latest(probe), when)


@pytest.mark.parametrize("victim,when,sig", CASES)
def test_a_process_killed_mid_run(tmp_path: Path, victim: str, when: str, sig: str,
                                  record_property) -> None:
    mcap = tmp_path / "run.mcap"
    probe = Probe(90)
    probe.listen(JointState, interface.JOINT_STATES)
    proc = subprocess.Popen(BRINGUP + RUN + ["--record", str(mcap), "--domain",
                                             bringup_domain(90)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env=ros_env(90))
    try:
        pid = child_pid(proc.pid, victim)
        _wait_kill_point(probe, mcap, victim, when)
        t_kill = time.monotonic()
        os.kill(pid, SIGNALS[sig])
        out, _ = proc.communicate(timeout=60)
        time.sleep(0.3)  # the last joint states still on their way
        samples = _speeds(probe)
    finally:
        probe.close()
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    after = [(round(t - t_kill, 3), round(v, 4)) for t, v in samples if t >= t_kill]
    t_still = still_from(samples, t_kill)
    stop = None if t_still is None else t_still - t_kill
    counts, truncated = decode(mcap)
    record_property("crash_exit", proc.returncode)
    record_property("crash_stop_s", "gone" if victim == "bridge" else
                    None if stop is None else round(stop, 3))
    record_property("crash_mcap", f"{sum(counts.values())} messages" + (", truncated" * truncated))
    print(f"{victim} SIG{sig} at {when}: exit {proc.returncode}, still after "
          f"{stop if stop is None else round(1000 * stop)} ms, MCAP {sum(counts.values())} "
          f"messages{' (truncated)' * truncated}; {out.strip().splitlines()[-1:]}")
    assert proc.returncode == 3, out
    assert f"{NAMED[victim]} died" in out, out
    if victim == "bridge":  # the simulated robot died with it: no pose after 0.2 s
        assert not [t for t, _ in after if t > 0.2], after[-5:]
    else:  # still from at most 0.2 s after the kill on, to the end
        assert stop is not None and stop < 0.2, [s for s in after if s[1] >= STILL]
    assert counts[interface.JOINT_STATES] > 0 and counts[interface.STATUS] > 0, counts
    assert truncated == (victim == "recorder" and sig == "KILL"), counts


def test_a_full_disk_under_the_recorder_stops_the_run_and_keeps_the_file(
        tmp_path: Path) -> None:
    """The record directory is a 400 kB tmpfs, in a private mount namespace (unshare; an
    unprivileged user gets a user namespace of its own); the file is copied out before
    the namespace and its tmpfs go."""
    assert shutil.which("unshare"), "unshare (util-linux) is needed for the tmpfs"
    disk, keep = tmp_path / "disk", tmp_path / "kept"
    disk.mkdir()
    keep.mkdir()
    mcap = disk / "run.mcap"
    unshare = ["unshare", "--mount", "--propagation", "private"]
    if os.geteuid() != 0:
        unshare[1:1] = ["--user", "--map-root-user"]
    script = (f'mount -t tmpfs -o size=400k tmpfs "{disk}" || exit 99; "$@"; code=$?; '
              f'cp "{mcap}" "{keep}/"; exit $code')
    args = ["--scenario", "push-high", "--seed", "1", "--record", str(mcap), "--domain",
            bringup_domain(91)]
    done = subprocess.run([*unshare, "sh", "-c", script, "sh", *BRINGUP, *args],
                          capture_output=True, text=True, timeout=240, env=ros_env(91))
    out = done.stdout + done.stderr
    print(out.strip().splitlines()[-3:])
    assert done.returncode == 3, out
    assert "recorder died (exit status 1): cannot write" in out, out
    assert "No space left on device" in out, out
    counts, truncated = decode(keep / "run.mcap")
    print(f"kept {sum(counts.values())} messages, truncated {truncated}: {dict(counts)}")
    assert counts[interface.JOINT_STATES] > 100, counts
