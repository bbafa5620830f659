"""Costs of Eq. 4 and Sec. 6: they add up to their terms and behave as the paper says."""

from __future__ import annotations

import numpy as np
import pytest

from tamp_planner.config import CostWeights
from tamp_planner.cost import edge_cost, trajectory_costs
from tamp_planner.task import push_terminal
from tamp_planner.world import World


def _moved(world: World, xy_path: list[tuple[float, float]]) -> np.ndarray:
    """Boundary states (1, n+1, nstate) with the target at the given planar positions."""
    x0 = world.get_state()
    yaw = world.object_poses(x0)[0, 2]
    return np.stack([world.with_poses(x0, objects=[[x, y, yaw]]) for x, y in xy_path])[None]


def test_terms_add_up_to_the_total(push_high_world: World) -> None:
    w = CostWeights()
    states = _moved(push_high_world, [(0.0, -0.2), (0.06, -0.1), (0.11, 0.0), (0.0, 0.1)])
    costs = trajectory_costs(push_high_world, states, np.array([3]), w)
    total_from_terms = sum(costs.term_totals().values())
    np.testing.assert_allclose(costs.total, total_from_terms)
    np.testing.assert_allclose(costs.per_action, sum(costs.terms.values()))
    assert set(costs.terms) == {"edge", "disturbance", "action", "terminal"}
    assert costs.term_totals()["action"][0] == pytest.approx(3 * w.k_act)
    # x = 0.11 on a 0.25 m strip with a 0.05 m margin is 0.035 m outside the safe zone
    assert costs.terms["edge"][0, 1] == pytest.approx(w.w_edge * np.exp(w.k_edge * 0.035))
    assert costs.terms["edge"][0, 0] == 0.0 and costs.terms["edge"][0, 2] == 0.0
    # disturbance w_s * dx^2 of the second action
    assert costs.terms["disturbance"][0, 1] == pytest.approx(w.w_disturb * (0.05**2 + 0.1**2))
    # terminal only on the last action: (R_o - R_g)^2 with R_o = 0.05 from (0, 0.15)
    assert costs.terms["terminal"][0, :2].tolist() == [0.0, 0.0]
    assert costs.terms["terminal"][0, 2] == pytest.approx(w.w_final * (0.05 - 0.04) ** 2)


def test_padding_beyond_a_rows_length_costs_nothing(push_high_world: World) -> None:
    states = _moved(push_high_world, [(0.0, -0.2), (0.0, -0.1), (0.0, 0.0)])
    short = trajectory_costs(push_high_world, states, np.array([1]), CostWeights())
    assert short.per_action[0, 1] == 0.0
    assert short.terms["terminal"][0, 0] > 0


def test_edge_cost_is_zero_inside_and_grows_outside(push_high_world: World) -> None:
    w = CostWeights()
    xs = np.array([0.0, 0.07, 0.08, 0.1, 0.12])
    pos = np.stack([xs, np.zeros_like(xs), np.full_like(xs, push_high_world.rest_z[0])], -1)
    cost = edge_cost(push_high_world, pos[:, None, :], w)
    assert cost[0] == 0.0 and cost[1] == 0.0
    assert np.all(np.diff(cost[1:]) > 0)


def test_fallen_object_is_expensive_but_finite(push_high_world: World) -> None:
    pos = np.array([[[0.0, 0.0, -1.0]]])
    cost = edge_cost(push_high_world, pos, CostWeights())
    assert np.isfinite(cost).all() and cost[0] > 1e5


def test_push_terminal_is_zero_inside_the_goal(push_low_world: World) -> None:
    x0 = push_low_world.get_state()
    inside = push_low_world.with_poses(x0, objects=[[0.1, 0.1, 0.0]])
    outside = push_low_world.with_poses(x0, objects=[[0.0, -0.15, 0.0]])
    assert push_terminal(push_low_world, inside) == 0.0
    assert push_terminal(push_low_world, outside) == pytest.approx((0.25 - 0.15) ** 2)
