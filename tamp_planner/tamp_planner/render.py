"""Scene snapshots with MuJoCo's offscreen renderer (EGL), as in the paper's Fig. 1 and 8.

`Snapshots` renders states of an episode's world to PNG files with a caption (the action
count), and joins them into one strip. `write_video` renders a `Timeline` (a state at each
time, the actions and the outcome) to an MP4 at real-time pace, captioned with the action
number, its speed and at the end the outcome; it renders after the episode, from recorded
states, so it never slows planning. Offscreen rendering needs an OpenGL backend:
the package sets `MUJOCO_GL=egl` unless the caller chose another, and the Makefile
installs the EGL libraries.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from contextlib import closing
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from .scene import Scene
from .world import World

if TYPE_CHECKING:
    from .episode import EpisodeResult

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

    def pixels(self, state: np.ndarray) -> np.ndarray:
        """The rendered view (HEIGHT, WIDTH, 3) uint8 of a state (nstate,)."""
        mujoco.mj_setState(self.world.model, self._data, state,
                           mujoco.mjtState.mjSTATE_FULLPHYSICS)
        mujoco.mj_forward(self.world.model, self._data)
        self._renderer.update_scene(self._data, camera=self._camera)
        return self._renderer.render()

    def image(self, state: np.ndarray, caption: str) -> Image.Image:
        """One captioned snapshot of a state (nstate,)."""
        frame = Image.new("RGB", (WIDTH, HEIGHT + CAPTION_H), "white")
        frame.paste(Image.fromarray(self.pixels(state)), (0, 0))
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
            paths.append(self.save(after[-1], "final",
                                   outcome_caption(self.world, success, failure, n)))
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


def outcome_caption(world: World, success: bool, failure: str | None, n_actions: int) -> str:
    """The caption of an episode's end, e.g. "Goal in 5 actions"."""
    actions = f"{n_actions} action{'' if n_actions == 1 else 's'}"
    if success:
        return f"{world.task.done_word} in {actions}"
    return f"Failed ({failure}) after {actions}"


# --- video -----------------------------------------------------------------------------------

VIDEO_FPS = 25  #: video frames per second of simulated or recorded time
VIDEO_BAND = 40  #: pixels of the caption band under a video frame (HEIGHT + it: 16k pixels)
END_HOLD_S = 1.0  #: seconds the end is held with the outcome after the last frame
Frame = tuple[float, np.ndarray]  #: (time s, state (nstate,))


@dataclass(frozen=True)
class Timeline:
    """What a video shows: `state_at(t)` for 0 <= t <= end_s (s from the start), the
    actions in order as (start time s, speed m/s; NaN if unknown), and from end_s on the
    outcome caption. `title` goes on the caption's second line."""

    end_s: float
    state_at: Callable[[float], np.ndarray]
    actions: Sequence[tuple[float, float]]
    outcome: str
    title: str = ""


def held(frames: Sequence[Frame]) -> Callable[[float], np.ndarray]:
    """state_at of time-ordered frames: the last state at or before t (else the first)."""
    times = np.array([t for t, _ in frames], dtype=float)

    def at(t: float) -> np.ndarray:
        i = int(np.searchsorted(times, t + 1e-9, side="right")) - 1
        return frames[max(0, i)][1]

    return at


def frame_times(end_s: float, fps: float = VIDEO_FPS, hold_s: float = END_HOLD_S) -> np.ndarray:
    """(n,) times (s) of a video's frames: every 1/fps from 0 to end_s, then the end held
    for hold_s (round(hold_s * fps) frames at end_s)."""
    n = int(math.floor(end_s * fps + 1e-6)) + 1
    return np.concatenate([np.arange(n) / fps, np.full(round(hold_s * fps), end_s)])


def caption_lines(timeline: Timeline, t: float) -> tuple[str, str]:
    """(action line, time line) of the frame at t (s): the action running and its speed,
    or the outcome from end_s on; the time and the title."""
    n = len(timeline.actions)
    k = sum(start <= t + 1e-9 for start, _ in timeline.actions)
    if t >= timeline.end_s - 1e-9:
        line = timeline.outcome
    elif k == 0:
        line = f"action 0/{n}: deciding"
    else:
        speed = timeline.actions[k - 1][1]
        line = f"action {k}/{n}: " + ("speed ?" if math.isnan(speed) else f"{speed:.3f} m/s")
    return line, f"t = {t:6.2f} s   {timeline.title}".rstrip()


def _font(size: int) -> ImageFont.ImageFont | ImageFont.FreeTypeFont:
    try:
        return ImageFont.load_default(size=size)
    except (TypeError, OSError):  # a Pillow without FreeType: the small bitmap font
        return ImageFont.load_default()


def video_frame(pixels: np.ndarray, lines: tuple[str, str]) -> np.ndarray:
    """A video frame (HEIGHT + VIDEO_BAND, WIDTH, 3) uint8: the view and two caption lines."""
    frame = Image.new("RGB", (WIDTH, HEIGHT + VIDEO_BAND), "white")
    frame.paste(Image.fromarray(pixels), (0, 0))
    draw = ImageDraw.Draw(frame)
    draw.text((8, HEIGHT + 2), lines[0], fill="black", font=_font(16))
    draw.text((8, HEIGHT + 22), lines[1], fill=(80, 80, 80), font=_font(13))
    return np.asarray(frame)


def video_problem(path: str | Path) -> str | None:
    """Why no video can be written to path (not an .mp4, no encoder installed), or None."""
    from importlib.util import find_spec

    if Path(path).suffix.lower() != ".mp4":
        return "must name an .mp4 file"
    if find_spec("imageio") is None or find_spec("imageio_ffmpeg") is None:
        return "needs imageio and imageio-ffmpeg (pinned in ros_ws/requirements.txt)"
    return None


def write_video(world: World, timeline: Timeline, path: Path, fps: float = VIDEO_FPS,
                hold_s: float = END_HOLD_S) -> int:
    """Render `timeline` to an MP4 (H.264, WIDTH x (HEIGHT + VIDEO_BAND)) at `fps` frames
    per second of its time, as `frame_times` says; returns the number of frames."""
    import imageio.v2 as imageio  # the video extra: imageio + imageio-ffmpeg's ffmpeg

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    times = frame_times(timeline.end_s, fps, hold_s)
    last: tuple[np.ndarray | None, np.ndarray | None] = (None, None)
    with closing(Snapshots(world, path.parent)) as shots, imageio.get_writer(
            path, format="FFMPEG", fps=fps, codec="libx264", quality=7,
            macro_block_size=16, ffmpeg_log_level="error") as writer:
        for t in times:
            state = timeline.state_at(float(t))
            if last[0] is None or not np.array_equal(state, last[0]):  # held: render once
                last = (state, shots.pixels(state))
            writer.append_data(video_frame(last[1], caption_lines(timeline, float(t))))
    return len(times)


def episode_timeline(frames: Sequence[Frame], action_ends_s: Sequence[float],
                     speeds: Sequence[float], decision_times_s: Sequence[float],
                     end_s: float, outcome: str, title: str = "") -> Timeline:
    """The timeline of an in-process episode from its recorded states.

    frames: (simulated time s, state) from the start state on: the state after each action,
    or denser (every few physics steps) where the executor reports them. action_ends_s: the
    simulated time (s) each action ended; end_s: the episode's simulated execution time (s).
    The world stands still while the planner decides, so decision i is a pause of
    decision_times_s[i] (wall-clock s) before action i: the video's time is the simulated
    time plus the decisions so far, and it ends at the episode's total time.
    """
    n = len(action_ends_s)
    starts = np.array([0.0, *action_ends_s][:n])  # simulated time (s) of each decision
    pauses = np.concatenate([[0.0], np.cumsum(decision_times_s[:n])])  # (n + 1,) s

    def shift(s: float) -> float:
        return s + float(pauses[int(np.searchsorted(starts, s - 1e-9, side="left"))])

    actions = [(float(s0 + pauses[i + 1]), float(v))
               for i, (s0, v) in enumerate(zip(starts, speeds, strict=True))]
    return Timeline(shift(end_s), held([(shift(t), x) for t, x in frames]), actions,
                    outcome, title)


def episode_video(scene: Scene, after: Sequence[np.ndarray], result: EpisodeResult,
                  path: Path, frames: Sequence[Frame] | None = None) -> int:
    """`write_video` of an in-process episode of `scene` (`tamp episode --video`): `after`
    holds the state (nstate,) after each action (their first element is the simulated
    time); frames, the denser (time s, state) frames of an executor hook where there are
    any (else the start state and `after`, each held until the next). Returns the frames."""
    world = World(scene)
    ends = [float(s[0]) for s in after]
    frames = frames or [(0.0, world.get_state()), *((t, s) for t, s in zip(ends, after,
                                                                          strict=True))]
    outcome = outcome_caption(world, result.success, result.failure, result.n_actions)
    title = f"{result.scenario} seed {result.seed}, {result.planner}"
    timeline = episode_timeline(frames, ends, result.action_speeds, result.decision_times_s,
                                result.execution_time_s, outcome, title)
    return write_video(world, timeline, path)
