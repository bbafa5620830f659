"""A team of threads that runs `mujoco.rollout` chunks from one shared queue.

`mujoco.rollout`'s own pool splits one batched call among its threads and waits for the
slowest. A decision makes several batches of different lengths (1 to 10 actions) back to
back, so its threads would idle at the end of every batch. A `Team` takes all the chunks
of one step at once, and a thread that finishes one takes the next: no barrier between
batches. `mujoco.rollout` releases the GIL, so Python threads run the physics in
parallel.

A chunk may carry a `prepare` step (drawing its noise forces). Prepare steps run one at a
time and in the chunks' order, so a random stream is consumed exactly as if one thread
had drawn everything first, while the other threads are already simulating.
"""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable, Iterator
from typing import NamedTuple

import mujoco
import mujoco.rollout
import numpy as np


class Chunk(NamedTuple):
    """Rows of equal length T rolled out by one thread."""

    x0: np.ndarray  #: (B, nstate) initial FULLPHYSICS states
    inputs: np.ndarray  #: (B, T, ncontrol) per-step inputs of `spec`
    spec: int  #: mjtState bits of the inputs
    out: np.ndarray  #: (B, T, nstate) filled with the state after every step
    prepare: Callable[[], None] | None = None  #: fills inputs before the rollout


class Team:
    """The calling thread plus nthread-1 helper threads, each with its own MjData and a
    single-thread `mujoco.rollout.Rollout`."""

    def __init__(self, model: mujoco.MjModel, nthread: int) -> None:
        self.model = model
        self.nthread = nthread
        self._members = [(mujoco.rollout.Rollout(nthread=0), mujoco.MjData(model))
                         for _ in range(nthread)]
        self._lock = threading.Lock()
        self._inboxes: list[queue.SimpleQueue] = [queue.SimpleQueue() for _ in range(nthread - 1)]
        self._done: queue.SimpleQueue = queue.SimpleQueue()
        self._threads = [threading.Thread(target=self._serve, args=(i + 1,), daemon=True,
                                          name=f"rollout-{i + 1}") for i in range(nthread - 1)]
        for t in self._threads:
            t.start()

    def close(self) -> None:
        """Stop the helper threads."""
        for box in self._inboxes:
            box.put(None)
        for t in self._threads:
            t.join()
        self._inboxes, self._threads = [], []
        for rollout, _data in self._members:
            rollout.close()

    def run(self, chunks: list[Chunk]) -> None:
        """Run every chunk, taken in the given order (put the longest first), and return
        when all are done. The first error of any thread is raised here."""
        shared = iter(chunks)
        helpers = self._inboxes[: len(chunks) - 1]
        for box in helpers:
            box.put(shared)
        error = self._drain(0, shared)
        for _ in helpers:
            error = self._done.get() or error
        if error is not None:
            raise error

    def _serve(self, i: int) -> None:
        while (shared := self._inboxes[i - 1].get()) is not None:
            self._done.put(self._drain(i, shared))

    def _drain(self, i: int, shared: Iterator[Chunk]) -> BaseException | None:
        rollout, data = self._members[i]
        try:
            while True:
                with self._lock:  # take the next chunk and prepare it, in order
                    chunk = next(shared, None)
                    if chunk is None:
                        return None
                    if chunk.prepare is not None:
                        chunk.prepare()
                rollout.rollout([self.model] * len(chunk.x0), [data], chunk.x0, chunk.inputs,
                                control_spec=chunk.spec, nstep=chunk.inputs.shape[1],
                                state=chunk.out, skip_checks=True)
        except BaseException as exc:  # handed to the caller of run()
            return exc


__all__ = ["Chunk", "Team"]
