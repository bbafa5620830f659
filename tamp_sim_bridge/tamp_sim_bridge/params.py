"""The sim bridge's parameters: names, defaults, units and validation (no rclpy here).

`parse_params` takes the raw values given on the command line (`--ros-args -p name:=value`
or a params file) and returns a validated `BridgeParams`, or raises `ParamError` naming the
first bad parameter (the scheme of `tamp_planner.ros.params`). Unknown names are errors
too, so that a typo never goes unnoticed. The bridge takes the planner's `physics.*`
settings too, so that both worlds step alike.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from tamp_planner.config import UNCERTAINTY_LEVELS, PhysicsConfig, PlannerConfig
from tamp_planner.reality import PRESETS, Reality, RealityError, load_reality
from tamp_planner.ros import params as rp
from tamp_planner.ros.params import REQUIRED, ParamError, param
from tamp_planner.scene import Scene
from tamp_planner.task import task_of

__all__ = ["NODE_NAME", "BridgeParams", "ParamError", "parse_params"]

NODE_NAME = "tamp_sim_bridge"  #: the node's name: its section of a params file


@dataclass(frozen=True)
class BridgeParams:
    """Validated settings of the sim bridge (metres, radians, seconds)."""

    scene_file: str = param(REQUIRED, rp.path, "the scene YAML the execution world is built "
                                               "from (settable at run time)",
                            example="scene.yaml")
    seed: int = param(0, rp.seed, "the episode's seed (its execution and sensing streams; "
                                  "settable at run time)")
    uncertainty: float = param(UNCERTAINTY_LEVELS["medium"], rp.uncertainty,
                               "noise slope b of Eq. 11: a level name (none, low, medium, "
                               "high) or a number", example="medium")
    real_time_factor: float = param(1.0, rp.positive, "sim s per wall s; other than 1: the "
                                                      "bridge publishes /clock")
    pose_rate_hz: float = param(120.0, rp.positive, "pose and joint-state rate (Hz of sim "
                                                    "time)")
    pose_noise_std: float = param(0.0, rp.nonneg, "noise on object x, y (m) and yaw (rad); "
                                                  "0: the reality's")
    pose_latency_s: float = param(0.0, rp.nonneg, "capture to publish delay (sim s); 0: the "
                                                  "reality's")
    reality: Reality = param(PRESETS["exact"], lambda v: _reality(v),
                             "how the cell differs from the planner's model: a preset "
                             "(exact, mild, lab) or a YAML file", example="exact")
    watchdog_s: float = param(0.1, rp.positive, "wall s without a command, then the gripper "
                                                "stops")
    max_linear_speed: float = param(PlannerConfig.max_linear_speed, rp.positive,
                                    "commands are clamped to this linear speed (m/s)")
    max_yaw_rate: float = param(PlannerConfig.max_yaw_rate, rp.positive,
                                "commands are clamped to this yaw rate (rad/s)")
    max_finger_speed: float = param(PlannerConfig.max_finger_speed, rp.positive,
                                    "commands are clamped to this finger speed (m/s)")
    workspace_margin: float = param(0.1, rp.nonneg, "the gripper is kept within the table "
                                                    "plus this margin (m)")
    physics: dict = rp.settings("physics.")  #: physics.* settings, as given to the planner
    scene: Scene = field(default=None)  # type: ignore[assignment]  # loaded, not a parameter
    physics_config: PhysicsConfig = field(default=None)  # type: ignore[assignment]

    @property
    def sim_time(self) -> bool:
        """Whether the bridge runs off real time and so publishes /clock."""
        return self.real_time_factor != 1.0


def _reality(value: object) -> Reality:
    if not isinstance(value, str) or not value:
        raise ValueError(f"must be a preset name or a file, got {value!r}")
    try:
        return load_reality(value)
    except RealityError as exc:
        raise ValueError(str(exc)) from None


def parse_params(raw: Mapping[str, object]) -> BridgeParams:
    """Validate raw parameter values (name -> value), load the scene and build its physics
    (the scene task's defaults with the given physics.* on top)."""
    p = rp.parse_params(BridgeParams, raw)
    scene = rp.scene_param(p.scene_file)
    cfg = rp.planner_config(task_of(scene).config, p.physics)
    return BridgeParams(**{**vars(p), "scene": scene, "physics_config": cfg.physics})
