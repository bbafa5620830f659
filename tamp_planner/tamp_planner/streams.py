"""The one seed derivation of an episode: seed -> independent random streams.

Every side of an episode draws from its own stream of the same seed, in-process and over
ROS alike: the planner's evaluation and optimizer samples, the execution world's velocity
noise (Eq. 10-11), and the motion-capture noise of a simulated cell. The sim bridge and
the planner node are given the same seed as `tamp episode`.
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


def episode_streams(seed: int) -> Streams:
    """The streams of episode `seed` (an integer >= 0): children 0, 1, 2 of
    SeedSequence(seed), so the planner and execution streams are those of earlier records."""
    planner, execution, sensing = np.random.SeedSequence(seed).spawn(3)
    return Streams(*(np.random.default_rng(s) for s in (planner, execution, sensing)))
