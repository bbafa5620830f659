"""Does TAMPC's first decision hold other Python threads up? A 20 ms ticker thread beside
two decisions on push-low seed 3 (test_live's run), in-process: the longest gap between
ticks during each (ms). tests/ros/test_live.py cites it.

Usage, from the repository root: .venv/bin/python results/load/first_decision_ticker.py
"""

from __future__ import annotations

import threading
import time

import numpy as np

from tamp_planner.planners import make_planner
from tamp_planner.scenarios import make_scene
from tamp_planner.streams import episode_streams
from tamp_planner.task import config_of
from tamp_planner.world import World

if __name__ == "__main__":
    ticks: list[float] = []
    stop = threading.Event()

    def tick() -> None:
        while not stop.is_set():
            ticks.append(time.monotonic())
            time.sleep(0.02)

    ticker = threading.Thread(target=tick, daemon=True)
    ticker.start()
    scene = make_scene("push-low", 3)
    cfg = config_of(scene)
    world = World(scene, cfg.physics)
    planner = make_planner("tampc", world, cfg, 0.075, episode_streams(3).planner)
    marks = [time.monotonic()]
    for _ in range(2):
        planner.decide(world.get_state())
        marks.append(time.monotonic())
    stop.set()
    ticker.join()
    t, gaps = np.array(ticks), np.diff(ticks)
    for name, a, b in (("first decision", *marks[:2]), ("second decision", *marks[1:])):
        during = (t[1:] > a) & (t[:-1] < b)
        print(f"{name}: {b - a:.2f} s, longest tick gap {1000 * gaps[during].max():.0f} ms")
    planner.close()
