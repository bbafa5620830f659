"""Alg. 2: n^k from n_min to n_max, straight constant-velocity lines to the goal."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tamp_planner.actions import get_action_sequences, n_actions, push_line, quasi_static_sequence
from tamp_planner.world import World


@pytest.mark.parametrize(("n_min", "n_max", "n"), [(1, 10, 5), (2, 4, 2), (1, 8, 4), (3, 3, 6)])
def test_n_k_matches_the_formula(n_min: int, n_max: int, n: int) -> None:
    counts = [n_actions(k, n_min, n_max, n) for k in range(n)]
    expected = [math.ceil((n_max - n_min) / (n - 1) * k) + n_min for k in range(n)]
    assert counts == expected
    assert counts[0] == n_min and counts[-1] == n_max


def test_paper_example_two_to_four_actions() -> None:
    # Fig. 2: N = 2, n_min = 2, n_max = 4 gives a fast (2) and a slow (4) sequence
    assert [n_actions(k, 2, 4, 2) for k in range(2)] == [2, 4]


def test_sequences_cover_the_same_line_at_different_speeds(push_low_world: World) -> None:
    x0 = push_low_world.get_state()
    dt = 0.5
    seqs = get_action_sequences(push_low_world, x0, 1, 10, 5, dt)
    start, end = push_line(push_low_world, x0)
    speeds = []
    for u in seqs:
        assert np.all(u == u[0])  # constant velocity
        np.testing.assert_allclose(start + u[:, :2].sum(0) * dt, end, atol=1e-12)
        assert np.all(u[:, 2:] == 0)
        speeds.append(np.linalg.norm(u[0, :2]))
    assert speeds == sorted(speeds, reverse=True)
    # the line heads for the goal: the end lies short of the goal centre by the contact standoff
    goal = np.array(push_low_world.scene.goal.center)
    assert np.linalg.norm(end - goal) < 0.2 and end[1] < goal[1]


def test_quasi_static_sequence_keeps_the_speed(push_low_world: World) -> None:
    u = quasi_static_sequence(push_low_world, push_low_world.get_state(), 0.03, 10, 0.5)
    assert len(u) == 10
    np.testing.assert_allclose(np.linalg.norm(u[:, :2], axis=1), 0.03)
