"""Shared fixtures of every test: seeded scenes, worlds and the planner configuration. No
ROS here: the ROS tests' fixtures are tests/ros/conftest.py's, so that the core's tests
(tests/core) run where rclpy is not installed."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # before anything imports mujoco (snapshot tests)
import sys

import pytest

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
