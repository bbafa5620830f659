"""A side-by-side preview of push-low and push-high (fast and slow) as an animated GIF.

Script::

    python bringup_scripts/preview.py [--seed 1] [--out docs/push_low_high_seed1.gif]
        [--scale 0.75] [--every 2]

It runs `tamp episode --scenario push-low --seed N --video ...` and the same for push-high
in this process, then puts the two videos side by side at real-time pace: every
`--every`-th frame (25 / every frames per second), each video's end held until the other
one ends, scaled by `--scale`, on one shared palette.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

TASKS = ("push-low", "push-high")
GAP = 6  #: pixels between the two videos


def run_videos(seed: int, directory: Path) -> list[Path]:
    """`tamp episode --video` of each task of TASKS at `seed`; returns the MP4 paths."""
    from tamp_planner.cli import main

    paths = []
    for task in TASKS:
        path = directory / f"{task}-{seed}.mp4"
        code = main(["episode", "--scenario", task, "--seed", str(seed), "--video", str(path)])
        print(f"{task} seed {seed}: {'success' if code == 0 else 'failed'}", file=sys.stderr)
        paths.append(path)
    return paths


def side_by_side(videos: list[Path], every: int, scale: float) -> list[Image.Image]:
    """Frames of the videos next to each other (each held at its end), every `every`-th
    frame, scaled by `scale`."""
    import imageio.v2 as imageio

    clips = []
    for path in videos:
        with imageio.get_reader(path) as reader:
            clips.append([np.asarray(f) for f in reader])
    n, (h, w, _) = max(len(c) for c in clips), clips[0][0].shape
    out = []
    for i in range(0, n, every):
        canvas = np.full((h, len(clips) * w + (len(clips) - 1) * GAP, 3), 255, np.uint8)
        for k, clip in enumerate(clips):
            canvas[:, k * (w + GAP): k * (w + GAP) + w] = clip[min(i, len(clip) - 1)]
        image = Image.fromarray(canvas)
        out.append(image.resize((round(image.width * scale), round(image.height * scale)),
                                Image.Resampling.LANCZOS))
    return out


def write_gif(frames: list[Image.Image], path: Path, fps: float) -> None:
    """An endlessly looping GIF at `fps`, on one adaptive palette taken from the first,
    middle and last frames (dithered, so the table's shading does not band)."""
    picks = [frames[0], frames[len(frames) // 2], frames[-1]]
    sample = Image.fromarray(np.concatenate([np.asarray(f) for f in picks]))
    palette = sample.quantize(colors=256, method=Image.Quantize.MEDIANCUT)
    quantized = [f.quantize(palette=palette, dither=Image.Dither.FLOYDSTEINBERG) for f in frames]
    path.parent.mkdir(parents=True, exist_ok=True)
    quantized[0].save(path, save_all=True, append_images=quantized[1:], loop=0,
                      duration=round(1000 / fps), optimize=True, disposal=1)


def main(argv: list[str] | None = None) -> int:
    """Run both episodes, then write the preview GIF."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", type=Path, default=Path("docs/push_low_high_seed1.gif"))
    p.add_argument("--scale", type=float, default=0.75)
    p.add_argument("--every", type=int, default=2, help="keep every N-th video frame")
    args = p.parse_args(argv)
    os.environ.setdefault("MUJOCO_GL", "egl")
    from tamp_planner.render import VIDEO_FPS

    with tempfile.TemporaryDirectory() as tmp:
        frames = side_by_side(run_videos(args.seed, Path(tmp)), args.every, args.scale)
    write_gif(frames, args.out, VIDEO_FPS / args.every)
    print(f"{args.out}: {len(frames)} frames, {args.out.stat().st_size / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
