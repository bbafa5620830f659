"""Fixtures of the ROS tests: each test's own ROS domains, processes and probes."""

from __future__ import annotations

import subprocess
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from rostools import DOMAINS, Probe, Starter, ros_env


@pytest.fixture(autouse=True)
def _own_domains() -> Iterator[None]:
    """The ROS domain ids a test took (rostools.ros_domain) are its own until it ends; set
    up before and torn down after the test's other fixtures, so its processes and probes
    are gone by then."""
    yield
    DOMAINS.release()


@pytest.fixture
def procs(tmp_path: Path) -> Iterator[Starter]:
    """Start processes with stdout+stderr to a file; kill whatever still runs at the end."""
    started: list[tuple[subprocess.Popen, object]] = []

    def start(cmd: list[str], domain: int, name: str) -> subprocess.Popen:
        """cmd on the test's domain `domain` (rostools.ros_domain), its log in tmp_path."""
        out = open(tmp_path / f"{name}.txt", "wb")  # closed below
        proc = subprocess.Popen(cmd, env=ros_env(domain), stdout=out, stderr=subprocess.STDOUT)
        proc.log_path = tmp_path / f"{name}.txt"  # type: ignore[attr-defined]
        started.append((proc, out))
        return proc

    yield start
    for proc, out in started:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
        out.close()


@pytest.fixture
def probe_on() -> Iterator[Callable[[int], Probe]]:
    """Make probes on a domain; each is closed at the end."""
    probes: list[Probe] = []

    def make(domain: int) -> Probe:
        probes.append(Probe(domain))
        return probes[-1]

    yield make
    for p in probes:
        p.close()
