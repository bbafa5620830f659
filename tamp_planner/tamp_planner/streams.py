"""The one seed derivation of an episode: seed -> independent random streams.

Every side of an episode draws from its own stream of the same seed, in-process and over
ROS alike: the planner's evaluation and optimizer samples, the execution world's velocity
noise (Eq. 10-11), the motion-capture noise of a simulated cell, and the draw of the
cell's errors from its reality (`tamp_planner.reality`). The sim bridge and the planner
node are given the same seed as `tamp episode`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Streams:
    """The random streams of one episode."""

    planner: np.random.Generator  #: optimizer variations and Q samples
    execution: np.random.Generator  #: the execution world's physics noise
    sensing: np.random.Generator  #: noise added to observed poses (simulated cell)
    cell: np.random.Generator  #: the draw of the execution world's errors (a reality)


def episode_streams(seed: int) -> Streams:
    """The streams of episode `seed` (an integer >= 0): children 0-3 of SeedSequence(seed),
    so the planner and execution streams are those of earlier records."""
    return Streams(*(np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(4)))
