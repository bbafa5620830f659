"""A planner in a process of its own (`PlannerConfig.planner_process`; issue 26).

Over ROS the next decision is prepared in a thread beside the command stream
(`tamp_planner.lookahead`). The planner's Python work holds the GIL there: run beside the
stream it opened a 350 ms gap in the commands, so the preparation waits until the
action's command has been streamed. `RemotePlanner` runs the planner in a child process
instead: the same methods (decide, predict, reevaluate, replan, warm), each a call over a
pipe, during which the calling thread holds no lock. Its preparation can then span the
whole action.

The child is started with the "spawn" method (a fork of a process whose DDS threads run
is not safe), builds its planning world from the scene and its planner from the same
settings, b and random generator, so it makes the decisions the planner would make
in-process, to the bit. A child that dies is a RuntimeError at the next call.
"""

from __future__ import annotations

import multiprocessing as mp
from multiprocessing.connection import Connection

import numpy as np

from .config import PlannerConfig
from .planners import Decision, Planner, check_name, make_planner
from .scene import Scene
from .world import World

#: the reply of a re-evaluation that kept the decision it was given (the caller's object)
_SAME = "same"
_START_S = 120.0  #: how long (s) the child may take to import and build its planner


class _Steps:
    """The child's physics-step counter as of the last call (`Rollouts.steps_simulated`)."""

    steps_simulated = 0


def _serve(conn: Connection, name: str, scene: Scene, cfg: PlannerConfig, b: float,
           rng: np.random.Generator) -> None:
    """The child: build the planner, then answer (method, args) until "close", or until
    the pipe is gone (the parent died: it exits quietly, the planner closed)."""
    world = World(scene, cfg.physics)
    planner = make_planner(name, world, cfg.replace(planner_process=False), b, rng)
    try:
        conn.send((True, None, 0))
        while True:
            method, args = conn.recv()
            if method == "close":
                break
            try:
                value = _answer(planner, method, args)
            except Exception as exc:  # the caller raises it
                conn.send((False, exc, planner.rollouts.steps_simulated))
                continue
            conn.send((True, value, planner.rollouts.steps_simulated))
    except (EOFError, OSError, KeyboardInterrupt):  # OSError: a reset or broken pipe
        pass
    finally:
        planner.close()
        conn.close()


def _answer(planner: Planner, method: str, args: tuple) -> object:
    """The child's answer to one call."""
    if method == "warm":
        return planner.warm
    if method == "set_warm":
        planner.warm = args[0]
        return None
    value = getattr(planner, method)(*args)
    return _SAME if method == "reevaluate" and value is args[0] else value


class RemotePlanner:
    """The planner `name` (tampc, uampc, mpc) for `world`'s scene, run in a child process
    (see the module docstring). world stays the caller's: its geometry judges and measures
    (`prediction_error`); the child plans in a world of its own built from the scene."""

    def __init__(self, name: str, world: World, cfg: PlannerConfig, b: float,
                 rng: np.random.Generator) -> None:
        self.name, self.world, self.cfg, self.b = name, world, cfg, float(b)
        self.task = world.task
        self.rollouts = _Steps()
        ctx = mp.get_context("spawn")
        self._conn, child = ctx.Pipe()
        self._process = ctx.Process(target=_serve, name=f"planner-{name}", daemon=True,
                                    args=(child, name, world.scene, cfg, b, rng))
        self._process.start()
        child.close()
        if not self._conn.poll(_START_S):
            self.close()
            raise RuntimeError(f"the planning process did not start in {_START_S:.0f} s")
        self._reply()

    def _reply(self) -> object:
        try:
            ok, value, steps = self._conn.recv()
        except (EOFError, OSError) as exc:
            code = self._process.exitcode
            raise RuntimeError(f"the planning process died (exit code {code})") from exc
        self.rollouts.steps_simulated = steps
        if not ok:
            raise value
        return value

    def _call(self, method: str, *args: object) -> object:
        try:
            self._conn.send((method, args))
        except (BrokenPipeError, OSError) as exc:
            raise RuntimeError("the planning process is gone") from exc
        return self._reply()

    def decide(self, state: np.ndarray) -> Decision:
        """`Planner.decide` in the child."""
        return self._call("decide", np.asarray(state, dtype=float))

    def predict(self, state: np.ndarray, action: np.ndarray) -> np.ndarray:
        """`Planner.predict` in the child."""
        return self._call("predict", np.asarray(state, dtype=float), np.asarray(action))

    def reevaluate(self, decision: Decision, state: np.ndarray) -> Decision:
        """`Planner.reevaluate` in the child; the very decision given where it is kept."""
        value = self._call("reevaluate", decision, np.asarray(state, dtype=float))
        return decision if value == _SAME else value

    def replan(self, decision: Decision, state: np.ndarray) -> Decision:
        """`Planner.replan` in the child."""
        return self._call("replan", decision, np.asarray(state, dtype=float))

    @property
    def warm(self) -> np.ndarray | None:
        """`Planner.warm` of the child."""
        return self._call("warm")

    @warm.setter
    def warm(self, controls: np.ndarray | None) -> None:
        self._call("set_warm", controls)

    def close(self) -> None:
        """Stop the child (at most 5 s for it to finish, then it is terminated)."""
        try:
            self._conn.send(("close", ()))
        except (BrokenPipeError, OSError):
            pass
        self._process.join(5.0)
        if self._process.is_alive():
            self._process.terminate()
            self._process.join(1.0)
        self._conn.close()


def make_policy(name: str, world: World, cfg: PlannerConfig, b: float,
                rng: np.random.Generator) -> Planner | RemotePlanner:
    """`planners.make_planner`, in a process of its own where cfg.planner_process says so
    (what an episode and the planner node call)."""
    if cfg.planner_process:
        check_name(name)  # the same error as in-process, before a child starts
        return RemotePlanner(name, world, cfg, b, rng)
    return make_planner(name, world, cfg, b, rng)


__all__ = ["RemotePlanner", "make_policy"]
