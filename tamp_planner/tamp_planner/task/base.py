"""The interface of a task family: what an episode asks of its task and nothing else.

In the spirit of dm_control's `Task`: a task owns its terminal cost, the path its
candidates follow, when it is ready (done, or ready for a scripted final step), the
verdict after that step, the distance from done, whether the optimizer samples the
fingers, the scripted grasp step, and its default planner settings. Nothing outside the
task modules asks which task a scene is.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

from ..config import CostWeights, PlannerConfig, config_from_overrides

if TYPE_CHECKING:
    from ..world import World


class Task:
    """A task family (the `task` of a scene). Subclasses override the task-specific parts;
    every method takes the world and a state (nstate,) or states (..., nstate)."""

    #: the scene's `task` field that selects this family
    name: str = ""
    #: flat planner-setting overrides of this family (names as in `config_from_overrides`)
    defaults: Mapping[str, object] = {}
    #: whether the optimizer samples finger velocities (Alg. 3's nu for the fingers)
    samples_fingers: bool = False
    #: the word for a success in captions ("Goal in 4 actions")
    done_word: str = "Goal"
    #: the failure of a final step that did not work (see `holds`)
    final_failure: str = "failed"
    #: whether this family's scenes have a goal region (the scene schema asks)
    has_goal: bool = True

    def config(self, **overrides: object) -> PlannerConfig:
        """This family's default PlannerConfig with flat overrides on top (`nthread=2`,
        `physics.timestep=0.005`, ...). Raises ValueError for an unknown or bad setting."""
        return config_from_overrides({**self.defaults, **overrides})

    def terminal(self, world: World, states: np.ndarray, w: CostWeights) -> np.ndarray:
        """The terminal cost L_f (unweighted by w_f) of states (..., nstate) -> (...,)."""
        raise NotImplementedError

    def path(self, world: World, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The candidates' path from `state`: waypoints (k, 2) (m, table frame) and the
        planar unit direction (2,) the gripper should face along it."""
        raise NotImplementedError

    def recovery_path(self, world: World, state: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray] | None:
        """A path (as `path`) that first brings the target back from the margin into the
        safe zone (`PlannerConfig.risk_recovery`); None where the family has none, or the
        target needs none."""
        return None

    def goal_distance(self, world: World, state: np.ndarray) -> float:
        """How far (m) the target is from done (0 when done)."""
        raise NotImplementedError

    def goal_size(self, world: World) -> float:
        """The accuracy (m) the task demands at its end: how near done `goal_distance`
        counts the target as there (push: the goal's radius)."""
        raise NotImplementedError

    def in_place(self, world: World, state: np.ndarray) -> bool:
        """The target is where the task wants it (before the rest check of the episode)."""
        raise NotImplementedError

    def final_step(self, world: World, cfg: PlannerConfig) -> tuple[np.ndarray, float] | None:
        """The scripted step once ready: (action (NU,), duration s), or None if there is
        none (the task is then done)."""
        return None

    def holds(self, world: World, state: np.ndarray) -> bool:
        """After the final step: whether it worked (a push has none: True)."""
        return True

