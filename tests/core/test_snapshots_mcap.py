"""bringup_scripts/snapshots.py: snapshots of a recorded run, from its MCAP file alone.

The recording is written here with mcap_ros2's writer in the ros2 profile, as the recorder
writes it (the same topics, types and definitions), from a real in-process episode: the
snapshots drawn from the file must match those drawn from the episode's own states.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from tamp_bringup import mcap_profile, snapshots
from tamp_planner.episode import run_episode
from tamp_planner.render import HEIGHT, Snapshots
from tamp_planner.scenarios import make_scene
from tamp_planner.world import World

REPO = Path(__file__).resolve().parents[2]

T0 = 1_700_000_000_000_000_000  #: log time (ns) of the recording's start
S = 1_000_000_000  #: one second (ns)
TYPES = {"pose": "geometry_msgs/msg/PoseStamped", "joints": "sensor_msgs/msg/JointState",
         "plan": "visualization_msgs/msg/MarkerArray",
         "status": "diagnostic_msgs/msg/DiagnosticArray"}


def _header(t: int) -> dict:
    return {"stamp": {"sec": t // S, "nanosec": t % S}, "frame_id": "table"}


def _pose(t: int, x: float, y: float, yaw: float, z: float) -> dict:
    return {"header": _header(t), "pose": {
        "position": {"x": x, "y": y, "z": z},
        "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)}}}


def _status(t: int, state: str, reason: str = "") -> dict:
    values = [{"key": "state", "value": state}, {"key": "reason", "value": reason}]
    return {"header": _header(t), "status": [{"level": 0, "name": "tamp_planner",
                                              "message": state, "hardware_id": "tamp_planner",
                                              "values": values}]}


class Log:
    """An MCAP file in the ros2 profile, written with mcap_ros2's writer."""

    def __init__(self, path: Path, world: World, compress: bool = False) -> None:
        from mcap.writer import CompressionType
        from mcap_ros2.writer import Writer

        self.world, self._file = world, open(path, "wb")  # closed in close
        self.writer = (Writer(self._file, chunk_size=1 << 20, compression=CompressionType.ZSTD)
                       if compress else
                       Writer(self._file, chunk_size=2048, compression=CompressionType.NONE))
        self.schemas = {k: self.writer.register_msgdef(v, mcap_profile.message_definition(v))
                        for k, v in TYPES.items()}

    def state(self, t: int, state: np.ndarray, offset: float = 0.0,
              stamp: int | None = None) -> None:
        """The poses of a state as the bridge publishes them (objects, tool, fingers), logged
        at t and stamped at `stamp` (default t; ns)."""
        w, at = self.world, t if stamp is None else stamp
        for name, (x, y, yaw), z in zip(w.object_names, w.object_poses(state),
                                        w.object_positions(state)[:, 2], strict=True):
            self.writer.write_message(f"/optitrack/{name}/pose", self.schemas["pose"],
                                      _pose(at, x + offset, y, yaw, z), log_time=t)
        gx, gy, gyaw, finger = w.gripper_pose(state)
        self.writer.write_message("/ur5/tool_pose", self.schemas["pose"],
                                  _pose(at, gx + offset, gy, gyaw, 0.025), log_time=t)
        joints = {"header": _header(at), "name": ["planar_x", "planar_y", "planar_yaw", "fingers"],
                  "position": [gx, gy, gyaw, finger], "velocity": [0.0] * 4, "effort": []}
        self.writer.write_message("/ur5/joint_states", self.schemas["joints"], joints, log_time=t)

    def plan(self, t: int) -> None:
        self.writer.write_message("/tamp/plan", self.schemas["plan"], {"markers": []},
                                  log_time=t)

    def status(self, t: int, state: str, reason: str = "") -> None:
        self.writer.write_message("/tamp/status", self.schemas["status"],
                                  _status(t, state, reason), log_time=t)

    def close(self) -> None:
        self.writer.finish()
        self._file.close()


@pytest.fixture(scope="module")
def episode() -> tuple:
    """push-high seed 1 at low noise (four actions): scene, initial state, states after each
    action, result."""
    scene = make_scene("push-high", 1)
    after: list[np.ndarray] = []
    result = run_episode(scene, "tampc", 0.05, 1, on_action=lambda i, d, s: after.append(s))
    return scene, World(scene).get_state(), after, result


def record(path: Path, episode: tuple) -> None:
    """The run as the recorder would log it: poses while the planner waits and decides, a
    plan per decision, poses while an action runs (to be ignored), the final status."""
    scene, initial, after, result = episode
    log = Log(path, World(scene))
    states = [initial, *after]
    log.status(T0, "running")
    for k in range(len(after)):  # decision k+1 is published at T0 + (k+1) s
        t = T0 + (k + 1) * S
        log.state(t - S // 5, states[k])
        log.state(t - S // 10, states[k])
        log.plan(t)
        log.status(t + 1000, "running")
        log.state(t + S // 3, states[k], offset=0.05)  # mid-action: not a snapshot
    end = T0 + (len(after) + 1) * S
    log.state(end - S // 10, states[-1])
    log.status(end, "success" if result.success else "failed", result.failure or "")
    log.state(end + S // 2, states[-1], offset=0.1)  # after the end: ignored
    log.status(end + S, "success" if result.success else "failed", result.failure or "")
    log.close()
    path.with_suffix(".scene.yaml").write_text(scene.to_yaml())


def _frames(directory: Path) -> dict[str, np.ndarray]:
    return {p.name: np.asarray(Image.open(p))[:HEIGHT].astype(int)
            for p in sorted(directory.glob("*.png")) if p.name != "strip.png"}


def test_snapshots_from_the_mcap_match_the_episode(tmp_path, episode) -> None:
    scene, initial, after, result = episode
    assert result.success and result.n_actions >= 3  # so there are middle frames
    record(tmp_path / "run.mcap", episode)
    direct = Snapshots(World(scene), tmp_path / "direct")
    direct.episode(initial, after, result.success, result.failure)
    direct.close()
    code = subprocess.run([sys.executable, str(REPO / "bringup_scripts" / "snapshots.py"),
                           str(tmp_path / "run.mcap"), "--out", str(tmp_path / "mcap")],
                          capture_output=True, text=True, timeout=120)
    assert code.returncode == 0, code.stderr
    assert "strip.png" in code.stdout
    want, got = _frames(tmp_path / "direct"), _frames(tmp_path / "mcap")
    assert set(got) == set(want) and {"initial.png", "final.png"} <= set(got)
    names = sorted(want)
    for name in names:  # each frame is its own state, not a neighbour's
        assert np.abs(got[name] - want[name]).mean() < 0.2, name
    for a, b in zip(names, names[1:], strict=False):
        assert np.abs(want[a] - want[b]).mean() > 0.5, (a, b)
    caption = np.asarray(Image.open(tmp_path / "mcap" / "final.png"))[HEIGHT:]
    assert np.array_equal(caption, np.asarray(Image.open(tmp_path / "direct" / "final.png"))
                          [HEIGHT:])  # "Goal in N actions"


def test_a_truncated_recording_renders_up_to_where_it_ends(tmp_path, episode, capsys) -> None:
    record(tmp_path / "run.mcap", episode)
    from mcap.reader import make_reader

    data = (tmp_path / "run.mcap").read_bytes()
    with open(tmp_path / "run.mcap", "rb") as f:  # cut inside the first chunk after decision 2
        chunks = make_reader(f).get_summary().chunk_indexes
    cut = next(c for c in chunks if c.message_end_time > T0 + 2 * S)
    (tmp_path / "cut.mcap").write_bytes(data[: cut.chunk_start_offset + cut.chunk_length // 2])
    paths = snapshots.render(tmp_path / "cut.mcap", tmp_path / "run.scene.yaml", tmp_path / "o")
    assert "ends early" in capsys.readouterr().err
    assert (tmp_path / "o" / "initial.png") in paths
    rec = snapshots.read_recording(tmp_path / "cut.mcap", ["object"])
    assert rec.truncated and rec.outcome is None and 1 <= len(rec.plans) < len(episode[2])
    assert max(rec.poses["/ur5/tool_pose"].times) < T0 + 3 * S
    assert snapshots.outcome(rec) == (False, "no outcome recorded")


def test_bad_inputs_exit_2_with_one_line(tmp_path, capsys, episode) -> None:
    (tmp_path / "text.mcap").write_text("not mcap")
    log = Log(tmp_path / "empty.mcap", World(episode[0]))
    log.state(T0, episode[1])
    log.close()
    (tmp_path / "empty.scene.yaml").write_text(episode[0].to_yaml())
    cases = {"missing.mcap": "no such file", "text.mcap": "not an MCAP file",
             "empty.mcap": "no decision"}
    for name, reason in cases.items():
        with pytest.raises(SystemExit) as exit_:
            snapshots.main([str(tmp_path / name), "--out", str(tmp_path / "o")])
        assert exit_.value.code == 2
        err = capsys.readouterr().err
        assert err.startswith("snapshots.py: error:") and reason in err and err.count("\n") == 1
    with pytest.raises(SystemExit):  # no scene beside it and none given
        snapshots.main([str(tmp_path / "empty.mcap"), "--scene", str(tmp_path / "none.yaml"),
                        "--out", str(tmp_path / "o")])
    assert "scene" in capsys.readouterr().err
