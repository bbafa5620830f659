"""Task families, one object each: `push` and `clutter` (see `base.Task`).

`task_of(scene)` is the one place where a scene's `task` name becomes behaviour: a World
holds the result (`World.task`), and `config_of(scene)` gives the family's planner
settings. Adding a family means a module here and a line in FAMILIES. The package imports
neither the scene schema nor the world at run time (it only names their types), so both
can build on it: the schema asks a family whether its scenes have a goal region, the
world holds its family.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ..config import PlannerConfig
from .base import Task
from .clutter import ClutterTask
from .push import PushTask, push_terminal

if TYPE_CHECKING:
    from ..scene import Scene

FAMILIES: dict[str, Task] = {t.name: t for t in (PushTask(), ClutterTask())}


def task_of(what: Scene | str) -> Task:
    """The task family of a scene, or by its name (`push`, `clutter`). Raises ValueError
    for an unknown name. (A World already holds its own: `world.task`.)"""
    name = what if isinstance(what, str) else what.task
    try:
        return FAMILIES[name]
    except KeyError:
        raise ValueError(f"unknown task {name!r}; known: {', '.join(FAMILIES)}") from None


def config_of(what: Scene | str, **overrides: object) -> PlannerConfig:
    """The planner settings of a scene's task family (or a family by name) with flat
    overrides on top (`nthread=2`, `physics.timestep=0.005`, ...). Raises ValueError for
    an unknown task or a bad setting."""
    return task_of(what).config(**overrides)


__all__ = ["FAMILIES", "ClutterTask", "PushTask", "Task", "config_of", "push_terminal",
           "task_of"]
