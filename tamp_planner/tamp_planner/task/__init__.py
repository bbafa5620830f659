"""Task families, one object each: `push` and `clutter` (see `base.Task`).

`task_of(scene)` is the one place where a scene's `task` name becomes behaviour; adding a
family means a module here and a line in FAMILIES.
"""

from __future__ import annotations

from ..scene import Scene
from ..world import World
from .base import Task
from .clutter import ClutterTask
from .push import PushTask, push_terminal

FAMILIES: dict[str, Task] = {t.name: t for t in (PushTask(), ClutterTask())}


def task_of(what: Scene | World | str) -> Task:
    """The task family of a scene, of a world's scene, or by its name (`push`, `clutter`).
    Raises ValueError for an unknown name."""
    name = what if isinstance(what, str) else (
        what.scene.task if isinstance(what, World) else what.task)
    try:
        return FAMILIES[name]
    except KeyError:
        raise ValueError(f"unknown task {name!r}; known: {', '.join(FAMILIES)}") from None


__all__ = ["FAMILIES", "ClutterTask", "PushTask", "Task", "push_terminal", "task_of"]
