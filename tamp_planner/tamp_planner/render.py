"""Scene snapshots with MuJoCo's offscreen renderer (EGL), as in the paper's Fig. 1 and 8.

`Snapshots` renders states of an episode's world to PNG files with a caption (the action
count), and joins them into one strip. Offscreen rendering needs an OpenGL backend:
the package sets `MUJOCO_GL=egl` unless the caller chose another, and the Makefile
installs the EGL libraries.
"""

from __future__ import annotations

from contextlib import closing
from pathlib import Path

import mujoco
import numpy as np
from PIL import Image, ImageDraw

from .scene import Scene
from .task import task_of
from .world import World

WIDTH, HEIGHT = 480, 360  #: pixels of one snapshot
CAPTION_H = 28  #: pixels of the caption band under each snapshot


class Snapshots:
    """Renders states of one world, top-down and slightly tilted, looking at the table."""

    def __init__(self, world: World, out: Path) -> None:
        self.world, self.out = world, Path(out)
        self.out.mkdir(parents=True, exist_ok=True)
        self._renderer = mujoco.Renderer(world.model, HEIGHT, WIDTH)
        self._data = mujoco.MjData(world.model)
        xmin, xmax, ymin, ymax = world.scene.table.bounds()
        self._camera = mujoco.MjvCamera()
        self._camera.lookat[:] = [(xmin + xmax) / 2, (ymin + ymax) / 2, 0.0]
        self._camera.distance = 1.1 * max(xmax - xmin, ymax - ymin) + 0.2
        self._camera.azimuth, self._camera.elevation = 90.0, -65.0
        self.frames: list[Image.Image] = []

    def image(self, state: np.ndarray, caption: str) -> Image.Image:
        """One captioned snapshot of a state (nstate,)."""
        mujoco.mj_setState(self.world.model, self._data, state,
                           mujoco.mjtState.mjSTATE_FULLPHYSICS)
        mujoco.mj_forward(self.world.model, self._data)
        self._renderer.update_scene(self._data, camera=self._camera)
        pixels = self._renderer.render()
        frame = Image.new("RGB", (WIDTH, HEIGHT + CAPTION_H), "white")
        frame.paste(Image.fromarray(pixels), (0, 0))
        ImageDraw.Draw(frame).text((8, HEIGHT + 8), caption, fill="black")
        return frame

    def save(self, state: np.ndarray, name: str, caption: str) -> Path:
        """Render, keep for the strip, and write DIR/<name>.png; returns the path."""
        frame = self.image(state, caption)
        self.frames.append(frame)
        path = self.out / f"{name}.png"
        frame.save(path)
        return path

    def strip(self, name: str = "strip") -> Path:
        """All saved snapshots side by side in DIR/<name>.png."""
        strip = Image.new("RGB", (WIDTH * len(self.frames), HEIGHT + CAPTION_H), "white")
        for i, frame in enumerate(self.frames):
            strip.paste(frame, (i * WIDTH, 0))
        path = self.out / f"{name}.png"
        strip.save(path)
        return path

    def episode(self, initial: np.ndarray, after: list[np.ndarray], success: bool,
                failure: str | None) -> list[Path]:
        """Snapshots of an episode as in Fig. 1: the initial scene, after about a third and
        two thirds of the actions, and the end with its action count; then the strip."""
        n = len(after)
        paths = [self.save(initial, "initial", "Initial scene")]
        for k in sorted({round(n / 3), round(2 * n / 3)} - {0, n}):
            paths.append(self.save(after[k - 1], f"after_{k:03d}", f"After {k} actions"))
        if n:
            done = task_of(self.world).done_word
            end = f"{done} in {n} actions" if success else f"Failed ({failure}) after {n} actions"
            paths.append(self.save(after[-1], "final", end))
        paths.append(self.strip())
        return paths

    def close(self) -> None:
        """Free the GL context."""
        self._renderer.close()


def render_episode(scene: Scene, after: list[np.ndarray], success: bool,
                   failure: str | None, out: Path) -> list[Path]:
    """`Snapshots.episode` of an in-process episode of `scene`, from its start state, in
    out; `after` holds the state (nstate,) after each action. Returns the PNG paths."""
    world = World(scene)
    with closing(Snapshots(world, out)) as shots:
        return shots.episode(world.get_state(), after, success, failure)
