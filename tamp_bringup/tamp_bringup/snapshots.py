"""Snapshots of a recorded run: the scene at its decisions, rendered from the MCAP file.

Script::

    python bringup_scripts/snapshots.py RUN.mcap [--scene SCENE.yaml] [--out DIR] [--video FILE.mp4]

It reads the object and tool poses (``/optitrack/<object>/pose``, ``/ur5/tool_pose`` and the
finger opening on ``/ur5/joint_states``, all in frame ``table``), the decisions (one
``/tamp/plan`` message each) and the outcome (``/tamp/status``) with mcap_ros2's decoder,
so it needs neither rclpy nor a ROS graph. It writes what ``tamp episode --render`` writes:
the scene at the first decision, after about a third and two thirds of the actions (the
poses when the next decision was published), the end (the poses when ``/tamp/status``
first said success or failed) with the outcome, and all of them in ``strip.png``. A file
that ends early (a killed recorder) is read up to where it ends.

``--video FILE.mp4`` renders the episode at real-time pace (25 frames per second of log
time, from its start, the first decision's time less its ``decision_time_s``, to the
outcome, then the end held for a second), with the action number, its speed
(``chosen_speed`` on ``/tamp/status``) and the outcome overlaid.

The scene defaults to RUN.scene.yaml, which bringup.py writes next to its recording.
Exit status: 0 written; 2 a missing or unreadable file, a bad scene, or no decision in it.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Iterator
from contextlib import closing
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, NoReturn

import numpy as np

from tamp_planner.cliargs import OneLineParser, fail
from tamp_planner.recording import Recording as McapFile
from tamp_planner.topics import (
    FINAL,
    JOINT_STATES,
    PLAN,
    STATUS,
    TOOL_POSE,
    body_topic,
    status_values,
)

MCAP_MAGIC = b"\x89MCAP0\r\n"


class SnapshotError(Exception):
    """The recording cannot be rendered (missing, not MCAP, no decision, bad scene)."""


@dataclass
class Series:
    """Samples of one topic: log times (ns) and values (n, k); `sort` before `at`."""

    times: list[int] = field(default_factory=list)
    values: list[list[float]] = field(default_factory=list)

    def sort(self) -> None:
        """Order the samples by log time (the recorder writes them as they arrive)."""
        order = sorted(range(len(self.times)), key=self.times.__getitem__)
        self.times = [self.times[i] for i in order]
        self.values = [self.values[i] for i in order]

    def at(self, t_ns: int) -> np.ndarray | None:
        """The last value logged at or before t_ns (else the first one); None if empty."""
        if not self.times:
            return None
        i = max(0, int(np.searchsorted(self.times, t_ns, side="right")) - 1)
        return np.asarray(self.values[i], dtype=float)


@dataclass
class Recording:
    """What a run's MCAP says about its episode."""

    poses: dict[str, Series]  #: topic -> [x, y, yaw] (m, m, rad) in frame table
    fingers: Series  #: finger opening (m) from /ur5/joint_states
    plans: list[int]  #: log time (ns) of each /tamp/plan message: one per decision
    #: action number -> the /tamp/status values of its decision (chosen_speed, decision_time_s)
    decisions: dict[int, dict[str, str]] = field(default_factory=dict)
    outcome: tuple[int, str, str] | None = None  #: (log time ns, state, reason), first final
    truncated: bool = False


def planar(pose: Any) -> list[float]:
    """[x, y, yaw] of a decoded geometry_msgs/Pose (yaw about z, as interface does)."""
    p, q = pose.position, pose.orientation
    yaw = np.arctan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
    return [float(p.x), float(p.y), float(yaw)]


def check_mcap(path: Path) -> None:
    """Raise SnapshotError unless path is a readable file that starts as MCAP does."""
    try:
        with open(path, "rb") as handle:
            magic = handle.read(len(MCAP_MAGIC))
    except OSError as exc:
        raise SnapshotError(f"cannot read {path}: {exc.strerror or exc}") from None
    if magic != MCAP_MAGIC:
        raise SnapshotError(f"not an MCAP file: {path}")


def _messages(path: Path, topics: list[str], rec: Recording) -> Iterator[tuple[str, int, Any]]:
    """(topic, log time ns, decoded message) in file order (`tamp_planner.recording`); sets
    rec.truncated on an early end or a damaged record, after every message before it."""
    check_mcap(path)
    mcap = McapFile(path)
    yield from mcap.messages(topics)
    rec.truncated = mcap.truncated


def read_recording(path: Path, objects: list[str]) -> Recording:
    """Poses, decisions and outcome of a run, for the named objects."""
    topics = [body_topic(n) for n in objects] + [TOOL_POSE]
    rec = Recording({t: Series() for t in topics}, Series(), [])
    for topic, t, msg in _messages(path, [*topics, JOINT_STATES, PLAN, STATUS], rec):
        if topic in rec.poses:
            rec.poses[topic].times.append(t)
            rec.poses[topic].values.append(planar(msg.pose))
        elif topic == JOINT_STATES and "fingers" in msg.name:
            rec.fingers.times.append(t)
            rec.fingers.values.append([float(msg.position[list(msg.name).index("fingers")])])
        elif topic == PLAN:
            rec.plans.append(t)
        elif topic == STATUS:
            _on_status(rec, t, status_values(msg))
    for series in (*rec.poses.values(), rec.fingers):
        series.sort()
    rec.plans.sort()
    return rec


def _on_status(rec: Recording, t_ns: int, values: dict[str, str]) -> None:
    """Note a /tamp/status: the values of each decision, the first final state."""
    if values.get("state") == "running" and "chosen_speed" in values and "n_actions" in values:
        rec.decisions.setdefault(int(values["n_actions"]), values)
    if rec.outcome is None and values.get("state") in FINAL:
        rec.outcome = (t_ns, values["state"], values.get("reason", ""))


def state_at(world: Any, rec: Recording, t_ns: int) -> np.ndarray:
    """The world's state at rest with every pose as last logged at t_ns (start poses where
    a topic has no sample)."""
    base = world.get_state()
    objects = [rec.poses[body_topic(n)].at(t_ns) for n in world.object_names]
    start = world.object_poses(base)
    objects = [p if p is not None else start[i] for i, p in enumerate(objects)]
    tool, finger = rec.poses[TOOL_POSE].at(t_ns), rec.fingers.at(t_ns)
    gripper = world.gripper_pose(base)
    if tool is not None:
        gripper[:3] = tool
    if finger is not None:
        gripper[3] = finger[0]
    state = world.with_poses(base, np.array(objects), gripper)
    right = world.model.joint("finger_right_joint").qposadr[0]  # coupled to the left one
    state[world.index.qpos0 + right] = gripper[3]
    return state


def sample_times(rec: Recording) -> tuple[int, list[int]]:
    """(time of the initial snapshot, time after each action) in ns: the first decision,
    each later decision, and the end (the final status, else the last pose logged)."""
    if not rec.plans:
        raise SnapshotError("no decision (/tamp/plan) in the recording")
    last_pose = max((max(s.times) for s in rec.poses.values() if s.times), default=rec.plans[-1])
    end = rec.outcome[0] if rec.outcome else last_pose
    return rec.plans[0], [*rec.plans[1:], end]


def outcome(rec: Recording) -> tuple[bool, str | None]:
    """(success, failure reason) as /tamp/status reported them."""
    if rec.outcome is None:
        return False, "no outcome recorded"
    _, state, reason = rec.outcome
    return state == "success", None if state == "success" else reason or state


def _load(mcap: Path, scene_file: Path) -> tuple[Any, Recording]:
    """The scene's world and the run's recording (a warning if the file ends early)."""
    from tamp_planner.scene import SceneError, load_scene
    from tamp_planner.world import World

    check_mcap(mcap)
    try:
        world = World(load_scene(scene_file))
    except (SceneError, OSError) as exc:
        raise SnapshotError(f"scene {scene_file}: {exc}") from None
    rec = read_recording(mcap, world.object_names)
    if rec.truncated:
        print(f"snapshots.py: warning: {mcap} ends early; rendered what it holds",
              file=sys.stderr)
    return world, rec


def render(mcap: Path, scene_file: Path, out: Path) -> list[Path]:
    """Write the run's snapshots and strip to out; returns the PNG paths."""
    from tamp_planner.render import Snapshots

    world, rec = _load(mcap, scene_file)
    first, after = sample_times(rec)
    success, failure = outcome(rec)
    with closing(Snapshots(world, out)) as shots:
        return shots.episode(state_at(world, rec, first), [state_at(world, rec, t) for t in after],
                             success, failure)


def _number(values: dict[str, str], key: str) -> float:
    try:
        return float(values[key])
    except (KeyError, ValueError):
        return float("nan")


def episode_start(rec: Recording) -> int:
    """Log time (ns) the episode began: its first decision's publication less its decision
    time (as /tamp/status says), else the first pose logged; never before that pose."""
    first_pose = min((s.times[0] for s in rec.poses.values() if s.times), default=rec.plans[0])
    decided = _number(rec.decisions.get(1, {}), "decision_time_s")
    if math.isnan(decided):
        return first_pose
    return max(first_pose, rec.plans[0] - round(decided * 1e9))


def timeline(world: Any, rec: Recording, title: str = "") -> Any:
    """The run as a `tamp_planner.render.Timeline`: time 0 at `episode_start`, the actions
    starting at their /tamp/plan messages, the end at the outcome (else the last pose); the
    state at each time as `state_at` (the poses last logged by then)."""
    from tamp_planner.render import Timeline, outcome_caption

    if not rec.plans:
        raise SnapshotError("no decision (/tamp/plan) in the recording")
    t0 = episode_start(rec)
    _, after = sample_times(rec)
    actions = [((t - t0) / 1e9, _number(rec.decisions.get(k, {}), "chosen_speed"))
               for k, t in enumerate(rec.plans, start=1)]
    success, failure = outcome(rec)
    return Timeline(max(0.0, (after[-1] - t0) / 1e9),
                    lambda t: state_at(world, rec, t0 + round(t * 1e9)), actions,
                    outcome_caption(world, success, failure, len(rec.plans)), title)


def render_video(mcap: Path, scene_file: Path, path: Path) -> int:
    """Write the run as an MP4 at real-time pace to path; returns the number of frames."""
    from tamp_planner.render import write_video

    world, rec = _load(mcap, scene_file)
    return write_video(world, timeline(world, rec, f"{mcap.name}: {world.scene.name}"), path)


def _fail(reason: str) -> NoReturn:
    fail("snapshots.py", reason)


def main(argv: list[str] | None = None) -> int:
    """Render the snapshots of the run named on the command line."""
    p = OneLineParser(tool="snapshots.py",
                      description="Render a recorded run (MCAP) as PNG snapshots and/or a video.")
    p.add_argument("mcap", type=Path, help="the run's .mcap file")
    p.add_argument("--scene", type=Path, help="scene YAML (default: RUN.scene.yaml beside it)")
    p.add_argument("--out", type=Path, metavar="DIR", help="write the PNG snapshots here")
    p.add_argument("--video", type=Path, metavar="FILE.mp4",
                   help="write the run as an MP4 at real-time pace")
    args = p.parse_args(argv)
    if args.out is None and args.video is None:
        _fail("give --out DIR, --video FILE.mp4 or both")
    if not args.mcap.is_file():
        _fail(f"no such file: {args.mcap}")
    os.environ.setdefault("MUJOCO_GL", "egl")  # before tamp_planner imports mujoco
    if args.video is not None:
        from tamp_planner.render import video_problem

        if problem := video_problem(args.video):
            _fail(f"--video {args.video}: {problem}")
    scene = args.scene or args.mcap.with_suffix(".scene.yaml")
    try:
        if args.out is not None:
            paths = render(args.mcap, scene, args.out)
            print(f"snapshots: {', '.join(str(p) for p in paths)}")
        if args.video is not None:
            print(f"video: {args.video} ({render_video(args.mcap, scene, args.video)} frames)")
    except SnapshotError as exc:
        _fail(str(exc))
    return 0


if __name__ == "__main__":
    sys.exit(main())
