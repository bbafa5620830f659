"""Episode videos: `tamp episode --video` and `snapshots.py RUN.mcap --video`, at real-time
pace (VIDEO_FPS frames per second of episode time, then the end held END_HOLD_S)."""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import imageio.v2 as imageio
import imageio_ffmpeg
import numpy as np
import pytest
from test_snapshots_mcap import T0, Log, S

from tamp_bringup import snapshots
from tamp_planner.cli import main
from tamp_planner.render import (
    END_HOLD_S,
    HEIGHT,
    VIDEO_BAND,
    VIDEO_FPS,
    WIDTH,
    Snapshots,
    Timeline,
    caption_lines,
    episode_timeline,
    frame_times,
)
from tamp_planner.scenarios import make_scene
from tamp_planner.world import World

REPO = Path(__file__).resolve().parents[2]

HOLD = round(END_HOLD_S * VIDEO_FPS)  #: frames of the held end


def _expected_frames(seconds: float) -> int:
    """Frames of a video of an episode `seconds` long: 0, 1/fps, ... <= seconds, the hold."""
    return int(math.floor(seconds * VIDEO_FPS + 1e-6)) + 1 + HOLD


def _diff(a: np.ndarray, b: np.ndarray) -> float:
    """Mean absolute difference of two images (0-255)."""
    return float(np.abs(a.astype(int) - b.astype(int)).mean())


def _frames(path: Path) -> list[np.ndarray]:
    with imageio.get_reader(path) as reader:
        return [np.asarray(f) for f in reader]


def test_timeline_pauses_for_each_decision_and_captions_the_action() -> None:
    a, b, c, mid = (np.full(3, v) for v in (0.0, 1.0, 2.0, 0.5))
    tl = episode_timeline([(0.0, a), (0.5, mid), (1.0, b), (2.0, c)], [1.0, 2.0],
                          [0.1, 0.2], [0.3, 0.2], 2.0, "Goal in 2 actions", "push")
    assert tl.end_s == pytest.approx(2.5)  # simulated 2.0 s + decisions 0.5 s
    assert [s for s, _ in tl.actions] == pytest.approx([0.3, 1.5])
    for t, want in ((0.0, a), (0.29, a), (0.81, mid), (1.31, b), (2.49, b), (2.5, c)):
        assert tl.state_at(t) is want, t
    assert caption_lines(tl, 0.1)[0] == "action 0/2: deciding"
    assert caption_lines(tl, 0.4)[0] == "action 1/2: 0.100 m/s"
    assert caption_lines(tl, 1.6) == ("action 2/2: 0.200 m/s", "t =   1.60 s   push")
    assert caption_lines(tl, 2.5)[0] == "Goal in 2 actions"
    assert len(frame_times(1.0)) == VIDEO_FPS + 1 + HOLD
    assert frame_times(1.0)[-1] == 1.0


def test_tamp_episode_video_has_one_frame_per_25th_of_the_episode(tmp_path, capsys) -> None:
    path = tmp_path / "push-low.mp4"
    code = main(["episode", "--scenario", "push-low", "--seed", "0", "--json", "--video",
                 str(path)])
    out, err = capsys.readouterr()
    assert code == 0 and f"video: {path}" in err
    result = json.loads(out.strip().splitlines()[-1])
    want = _expected_frames(result["total_time_s"])  # planning pauses + simulated execution
    assert imageio_ffmpeg.count_frames_and_secs(str(path)) == (want, pytest.approx(want / 25))
    frames = _frames(path)
    assert len(frames) == want and frames[0].shape == (HEIGHT + VIDEO_BAND, WIDTH, 3)
    world = World(make_scene("push-low", 0))
    shots = Snapshots(world, tmp_path)
    first = shots.pixels(world.get_state()).astype(int)
    shots.close()
    assert np.abs(frames[0][:HEIGHT].astype(int) - first).mean() < 3  # the start scene
    view = [f[:HEIGHT].astype(int) for f in frames]
    assert np.abs(view[-1] - view[0]).mean() > 0.5  # the object was pushed
    assert max(_diff(f, frames[-1]) for f in frames[-HOLD:]) < 0.5  # the end, held


def test_a_bad_video_name_exits_2_before_the_episode(tmp_path, capsys) -> None:
    code = main(["episode", "--scenario", "push-low", "--video", str(tmp_path / "x.gif")])
    assert code == 2 and ".mp4" in capsys.readouterr().err
    (tmp_path / "run.mcap").write_bytes(b"")
    for flags, reason in (["--video", str(tmp_path / "x.avi")], ".mp4"), ([], "--out"):
        with pytest.raises(SystemExit) as exit_:
            snapshots.main([str(tmp_path / "run.mcap"), *flags])
        assert exit_.value.code == 2 and reason in capsys.readouterr().err


def _status(log: Log, t: int, state: str, **values: object) -> None:
    kv = [{"key": "state", "value": state}] + [{"key": k, "value": str(v)}
                                               for k, v in values.items()]
    msg = {"header": {"stamp": {"sec": t // S, "nanosec": t % S}, "frame_id": "table"},
           "status": [{"level": 0, "name": "tamp_planner", "message": state,
                       "hardware_id": "tamp_planner", "values": kv}]}
    log.writer.write_message("/tamp/status", log.schemas["status"], msg, log_time=t)


@pytest.fixture(scope="module")
def run(tmp_path_factory) -> tuple[Path, float]:
    """An MCAP of two actions as the recorder logs a run: poses at 120 Hz from T0, plan k
    at 0.5 + 1.5 (k - 1) s after a decision of 0.3 s (so the episode starts at 0.2 s), each
    action 1 s of motion then rest, the outcome 1.5 s after the last plan. Returns (path,
    the episode's span from its start to the outcome in s)."""
    path = tmp_path_factory.mktemp("run") / "run.mcap"
    scene = make_scene("push-low", 0)
    world = World(scene)
    x0 = world.get_state()
    states = [x0, world.with_poses(x0, [[0.05, -0.1, 0.3]], [0.0, -0.3, 0.2]),
              world.with_poses(x0, [[0.1, 0.05, 0.6]], [0.1, -0.2, 0.4])]
    log, plans = Log(path, world), [T0 + S // 2 + k * 3 * S // 2 for k in range(2)]
    end = plans[-1] + 3 * S // 2
    for t in range(T0, end + S // 2, S // 120):  # poses after the end are ignored
        k = sum(p <= t for p in plans)
        f = 0.0 if k == 0 else min(1.0, (t - plans[k - 1]) / S)
        state = states[k] if k == 0 else (1 - f) * states[k - 1] + f * states[k]
        log.state(t, state)
    for k, t in enumerate(plans, start=1):
        log.plan(t)
        _status(log, t + 1000, "running", chosen_speed=f"{0.1 * k:.4f}", n_actions=k,
                decision_time_s="0.3000")
    _status(log, end, "success", reason="", n_actions=2)
    log.close()
    path.with_suffix(".scene.yaml").write_text(scene.to_yaml())
    return path, (end - plans[0] + 3 * S // 10) / S


def test_mcap_video_is_real_time_from_the_recording(tmp_path, run) -> None:
    mcap, span = run
    video = tmp_path / "run.mp4"
    code = subprocess.run([sys.executable, str(REPO / "bringup_scripts" / "snapshots.py"),
                           str(mcap), "--video", str(video)],
                          capture_output=True, text=True, timeout=120)
    assert code.returncode == 0, code.stderr
    want = _expected_frames(span)
    assert f"video: {video} ({want} frames)" in code.stdout
    assert imageio_ffmpeg.count_frames_and_secs(str(video)) == (want, pytest.approx(want / 25))
    frames = _frames(video)
    world = World(make_scene("push-low", 0))
    rec = snapshots.read_recording(mcap, world.object_names)
    start = snapshots.episode_start(rec)
    assert start == T0 + S // 5  # the first plan less its decision time
    shots = Snapshots(world, tmp_path)
    for i in (0, 10, 20, 30, 50, 60, 100, want - 1):  # each frame shows the poses of its time
        t = frame_times(span)[i]
        view = shots.pixels(snapshots.state_at(world, rec, start + round(t * 1e9)))
        assert _diff(frames[i][:HEIGHT], view) < 0.7, i  # H.264 leaves 0.6; a frame late: 0.8
    shots.close()
    moving = [np.abs(frames[i + 1][:HEIGHT].astype(int) - frames[i][:HEIGHT]).mean()
              for i in range(9, 31)]  # action 1 moves from 0.3 s to 1.3 s: every frame
    assert min(moving) > 0.05
    line = [f[HEIGHT: HEIGHT + 20] for f in frames]  # the action line of the caption
    same = [_diff(line[a], line[b]) for a, b in ((2, 6), (10, 20), (55, 65))]
    other = [_diff(line[a], line[b]) for a, b in ((6, 12), (20, 60), (65, want - 1))]
    assert max(same) < 0.2 and min(other) > 1.0, (same, other)  # deciding, actions, outcome
    assert max(_diff(f, frames[-1]) for f in frames[-HOLD:]) < 0.5  # "Goal in 2 actions"


def test_mcap_timeline_reads_speeds_and_outcome(run) -> None:
    mcap, span = run
    world = World(make_scene("push-low", 0))
    tl: Timeline = snapshots.timeline(world, snapshots.read_recording(mcap, world.object_names))
    assert tl.end_s == pytest.approx(span)
    assert tl.actions == [(pytest.approx(0.3), 0.1), (pytest.approx(1.8), 0.2)]
    assert tl.outcome == "Goal in 2 actions"
    assert caption_lines(tl, 1.0)[0] == "action 1/2: 0.100 m/s"
