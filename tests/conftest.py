"""Shared fixtures: seeded scenes, worlds and a small, fast planner configuration."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before anything imports mujoco (snapshot tests)
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from rostools import DOMAINS, Probe, Starter, ros_env
from tamp_planner.config import PlannerConfig
from tamp_planner.scenarios import make_scene
from tamp_planner.world import World


@pytest.fixture
def push_high_world() -> World:
    """The planning world of push-high seed 1."""
    return World(make_scene("push-high", 1))


@pytest.fixture
def push_low_world() -> World:
    """The planning world of push-low seed 1."""
    return World(make_scene("push-low", 1))


@pytest.fixture
def cfg() -> PlannerConfig:
    """The default planner configuration."""
    return PlannerConfig()


@pytest.fixture(autouse=True)
def _ament_prefix(monkeypatch: pytest.MonkeyPatch) -> None:
    if not os.environ.get("AMENT_PREFIX_PATH"):
        monkeypatch.setenv("AMENT_PREFIX_PATH", sys.prefix)
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")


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
