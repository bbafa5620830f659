"""The clutter family (Sec. 8.2): bring the target into the hand among other objects, then
close the fingers on it (see `tamp_planner.grasp`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .. import grasp
from ..config import CostWeights, PlannerConfig
from .base import Task

if TYPE_CHECKING:
    from ..world import World


class ClutterTask(Task):
    """Reach the target with the hand point; once it rests in the hand, grasp it."""

    name = "clutter"
    #: chosen: a clutter physics step costs 6-10x a push step (up to 8 objects, ~30
    #: contacts), and with the push settings a decision took 5-20 s on 2 cores. A 10 ms step
    #: halves that; against a 1 ms reference its planning error on clutter pushes is of the
    #: same order as 5 ms's (tests/core/test_physics_accuracy.py): many contacts make the outcome
    #: chaotic at any step. I_max 3 halves it again. Noise only near the gripper: see
    #: `PhysicsConfig.noise_reach`.
    defaults = {"physics.timestep": 0.01, "physics.noise_reach": 0.15, "i_max": 3}
    #: chosen: sampled, but nu_finger is 0 (`PlannerConfig.nu_finger`)
    samples_fingers = True
    done_word = "Grasped"
    final_failure = "grasp_missed"
    has_goal = False  #: the target is grasped where it stands

    def terminal(self, world: World, states: np.ndarray, w: CostWeights) -> np.ndarray:
        return grasp.grasp_terminal(world, states, w.w_phi)

    def path(self, world: World, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return grasp.approach_path(world, state)

    def goal_distance(self, world: World, state: np.ndarray) -> float:
        return float(grasp.grasp_errors(world, state)[0])

    def goal_size(self, world: World) -> float:
        """HAND_TOLERANCE: the d_T within which L_f is zero (the hand's goal)."""
        return grasp.HAND_TOLERANCE

    def in_place(self, world: World, state: np.ndarray) -> bool:
        return grasp.in_hand(world, state)

    def final_step(self, world: World, cfg: PlannerConfig) -> tuple[np.ndarray, float]:
        speed = cfg.max_finger_speed
        return grasp.close_action(speed), grasp.close_duration(world, speed)

    def holds(self, world: World, state: np.ndarray) -> bool:
        return grasp.holds(world, state)
