"""The planner node's view of motion capture: health and rest, without ROS."""

from __future__ import annotations

import math

import numpy as np

from tamp_planner.observer import Observer, Sample


def _feed(obs: Observer, body: str, t0: float, t1: float, x=lambda t: 0.0) -> None:
    t = t0
    while t <= t1 + 1e-9:
        obs.update(body, Sample(t, x(t), 0.0, 0.04, 0.0))
        t += 1 / 120


def test_missing_stale_and_nan_are_problems_with_reasons() -> None:
    obs = Observer(["object", "tool"])
    assert obs.problem(0.0) == "no pose of object yet"
    _feed(obs, "object", 0.0, 1.0)
    _feed(obs, "tool", 0.0, 1.0)
    assert obs.problem(1.05) is None
    assert obs.problem(1.3).startswith("pose of object is stale")
    obs.update("object", Sample(1.31, math.nan, 0.0, 0.04, 0.0))
    _feed(obs, "tool", 1.0, 1.31)
    assert obs.problem(1.32) == "pose of object is not finite"


def test_rest_needs_a_full_still_window() -> None:
    obs = Observer(["object"])
    _feed(obs, "object", 0.0, 0.1)
    assert not obs.at_rest(0.1)  # not a full window yet
    _feed(obs, "object", 0.1, 0.5)
    assert obs.at_rest(0.5)
    _feed(obs, "object", 0.5, 0.8, x=lambda t: 0.1 * (t - 0.5))  # sliding at 0.1 m/s
    assert not obs.at_rest(0.8)
    _feed(obs, "object", 0.8, 1.1, x=lambda t: 0.03)
    assert obs.at_rest(1.1)


def test_time_going_back_restarts_the_history() -> None:
    obs = Observer(["object"])
    _feed(obs, "object", 5.0, 6.0)
    obs.update("object", Sample(0.5, 0.0, 0.0, 0.04, 0.0))
    assert obs.latest("object").t == 0.5
    assert not obs.at_rest(0.5)


def test_rest_is_seen_through_millimetres_of_motion_capture_noise() -> None:
    rng = np.random.default_rng(7)
    for speed, expected in ((0.0, True), (0.05, False)):
        rests = []
        for _trial in range(20):
            obs = Observer(["object"])
            t = np.arange(0.0, 0.3, 1 / 120)
            noise = 0.002 * rng.standard_normal((len(t), 3))  # the lab reality's 2 mm
            for ti, (nx, ny, nyaw) in zip(t, noise, strict=True):
                obs.update("object", Sample(ti, speed * ti + nx, ny, 0.04, 5 * nyaw))
            rests.append(obs.at_rest(float(t[-1])))
        # still: nearly always judged at rest (the old peak-to-peak test: never)
        assert (np.mean(rests) >= 0.8) if expected else not any(rests), (speed, rests)
