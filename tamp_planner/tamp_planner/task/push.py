"""The push family (Sec. 8.1, Fig. 8): push the target's centre into the goal circle."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..actions import push_path, push_route, recovery_route, unit
from ..config import CostWeights
from .base import Task

if TYPE_CHECKING:
    from ..world import World


def push_terminal(world: World, states: np.ndarray) -> np.ndarray:
    """(R_o - R_g)^2 outside the goal circle, 0 inside; states (..., nstate) -> (...,)."""
    goal = world.scene.goal
    xy = world.object_positions(states)[..., world.target_index, :2]
    r_o = np.linalg.norm(xy - np.array(goal.center), axis=-1)
    return np.maximum(r_o - goal.radius, 0.0) ** 2


class PushTask(Task):
    """Push the target into the goal region; done once it is inside, everything at rest."""

    name = "push"

    def terminal(self, world: World, states: np.ndarray, w: CostWeights) -> np.ndarray:
        return push_terminal(world, states)

    def path(self, world: World, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        route = push_route(world, state)  # once: on a union of rectangles it is a small search
        return push_path(world, state, route), unit(route[1] - route[0])

    def recovery_path(self, world: World, state: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray] | None:
        route = recovery_route(world, state)
        if route is None:
            return None
        return push_path(world, state, route), unit(route[1] - route[0])

    def goal_distance(self, world: World, state: np.ndarray) -> float:
        return float(np.sqrt(push_terminal(world, state)))

    def goal_size(self, world: World) -> float:
        return float(world.scene.goal.radius)

    def in_place(self, world: World, state: np.ndarray) -> bool:
        return self.goal_distance(world, state) == 0.0
