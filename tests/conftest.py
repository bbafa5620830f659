"""Shared fixtures: seeded scenes, worlds and a small, fast planner configuration."""

from __future__ import annotations

import pytest

from tamp_planner.config import PlannerConfig
from tamp_planner.tasks import make_scene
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
