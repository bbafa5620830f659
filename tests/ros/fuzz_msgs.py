"""Bad velocity commands for the nodes' input fuzz (test_sim_bridge, test_ur5_driver): NaN,
inf and huge values, a wrong frame, stamps from the future and the past, mixed with good
and over-limit ones, published as fast as Python can (bursts of about 10 kHz)."""

from __future__ import annotations

import time

import numpy as np
from geometry_msgs.msg import TwistStamped
from rclpy.duration import Duration

from tamp_planner.ros.interface import FRAME, twist_msg

KINDS = ("nan", "inf", "huge", "frame", "future", "past", "over", "good")


def bad_twist(rng: np.random.Generator, kind: str, now, limit: float) -> TwistStamped:
    """One command of a kind (KINDS); now: rclpy Time; limit: the node's speed limit (m/s)."""
    v = rng.uniform(-limit, limit, 3)
    if kind == "over":
        v *= 1e3
    elif kind == "huge":
        v[rng.integers(3)] = rng.choice([1e30, -1e300, 1e9])
    elif kind in ("nan", "inf"):
        v[rng.integers(3)] = np.nan if kind == "nan" else rng.choice([np.inf, -np.inf])
    stamp = now
    if kind in ("future", "past"):
        stamp = now + Duration(seconds=5.0) if kind == "future" else now - Duration(seconds=5.0)
    msg = twist_msg(*v, stamp.to_msg(), frame="world" if kind == "frame" else FRAME)
    return msg


def burst(pub, clock, limit: float, seconds: float, seed: int = 0) -> dict[str, int]:
    """Publish a random mix of KINDS on pub for `seconds` (s), as fast as it goes; the
    count sent of each kind."""
    rng = np.random.default_rng(seed)
    sent = dict.fromkeys(KINDS, 0)
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        kind = KINDS[rng.integers(len(KINDS))]
        pub.publish(bad_twist(rng, kind, clock.now(), limit))
        sent[kind] += 1
    return sent
