"""The planner node's parameters: names, defaults, checks and what they load (no rclpy here).

`parse_params` takes the raw values given to the node (`--ros-args -p name:=value` or a
params file) and returns a validated `PlannerNodeParams` with its scene and planner
settings loaded, or raises `ParamError` naming the first bad parameter (the scheme of
`tamp_planner.ros.params`). Every planner setting of `tamp_planner.config` is a parameter
too, by its flat name (`dt`, `weights.w_edge`, `physics.timestep`, ...); an unset one takes
the scene task's default.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from ..config import TIME_LIMIT_S, UNCERTAINTY_LEVELS, PlannerConfig
from ..planners import PLANNERS
from ..scene import Scene
from ..task import task_of
from . import params as rp
from .params import REQUIRED, param

NODE_NAME = "tamp_planner"
#: The node's own defaults, over the scene task's: over ROS the planner plans in a process
#: of its own, so the next decision is prepared from the action's start, beside the
#: command stream (`tamp_planner.remote`). `make demo`'s total was 1.45x its execution with
#: it against 2.25x without (docs/planner.md, "Repairing at rest"). In-process episodes
#: keep the task's default (off): there no stream runs beside the planner.
NODE_SETTINGS: dict[str, object] = {"planner_process": True}


@dataclass(frozen=True)
class PlannerNodeParams:
    """The planner node's parameters (m, s, Hz)."""

    scene_file: str = param(REQUIRED, rp.path, "the scene YAML; its objects are the bodies",
                            example="scene.yaml")
    planner: str = param("tampc", rp.one_of(*PLANNERS),
                         f"the planner: {', '.join(PLANNERS)} (TAMPC is Alg. 1; the others "
                         "are the baselines of Sec. 7)")
    uncertainty: float = param(UNCERTAINTY_LEVELS["medium"], rp.uncertainty,
                               "b of the planner's evaluation: a level name (none, low, "
                               "medium, high), a number or a `tamp calibrate` file",
                               example="medium")
    seed: int = param(0, rp.seed, "the episode's seed (its planner stream)")
    time_limit_s: float = param(TIME_LIMIT_S, rp.positive, "planning plus execution (s)")
    command_rate_hz: float = param(50.0, rp.at_least(50.0), "rate of /tamp/cmd_vel (Hz)")
    await_recorder: str = param("", doc="node name of a recorder whose subscriptions must "
                                        "match the planner's publishers before it acts "
                                        "('': none)")
    await_recorder_s: float = param(15.0, rp.positive, "how long to wait for it (s)")
    #: planner settings by flat name, over NODE_SETTINGS, over the scene task's defaults
    settings: dict = rp.settings(defaults=NODE_SETTINGS)
    scene: Scene = field(default=None)  # type: ignore[assignment]  # loaded, not a parameter
    config: PlannerConfig = field(default=None)  # type: ignore[assignment]


def parse_params(raw: Mapping[str, object]) -> PlannerNodeParams:
    """Validate raw parameter values (name -> value), load the scene and build the planner
    settings (the scene task's defaults, NODE_SETTINGS over them, the given ones on top)."""
    p = rp.parse_params(PlannerNodeParams, raw)
    scene = rp.scene_param(p.scene_file)
    cfg = rp.planner_config(task_of(scene).config, {**rp.node_defaults(PlannerNodeParams),
                                                    **p.settings})
    return PlannerNodeParams(**{**vars(p), "scene": scene, "config": cfg})


__all__ = ["NODE_NAME", "NODE_SETTINGS", "PlannerNodeParams", "parse_params"]
