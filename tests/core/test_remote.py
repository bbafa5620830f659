"""A planner in a process of its own (`tamp_planner.remote`): the same decisions, and a
child that fails or dies is an error at the caller."""

from __future__ import annotations

import re

import numpy as np
import pytest

from tamp_planner.episode import run_episode
from tamp_planner.planners import make_planner
from tamp_planner.remote import RemotePlanner, make_policy
from tamp_planner.scenarios import make_scene
from tamp_planner.task import config_of


def test_in_a_process_of_its_own_the_episode_makes_the_same_decisions() -> None:
    scene = make_scene("push-high", 1)
    cfg = config_of(scene, nthread=1)
    here = run_episode(scene, "tampc", 0.075, 1, cfg)
    there = run_episode(scene, "tampc", 0.075, 1, cfg.replace(planner_process=True))
    assert here.n_actions >= 2
    assert there.action_speeds == here.action_speeds
    assert there.repairs == here.repairs  # kept ones too: the very decision comes back
    assert there.decision_steps == here.decision_steps  # the child's steps are counted
    assert there.prediction_errors_m == here.prediction_errors_m
    assert there.success == here.success


def test_a_failure_in_the_child_is_raised_at_the_caller(push_high_world, cfg) -> None:
    x0 = push_high_world.get_state()
    local = make_planner("mpc", push_high_world, cfg.replace(nthread=1), 0.0,
                         np.random.default_rng(0))
    with pytest.raises(Exception) as here:  # a state of the wrong size
        local.decide(x0[:3])
    local.close()
    planner = make_policy("mpc", push_high_world, cfg.replace(nthread=1, planner_process=True),
                          0.0, np.random.default_rng(0))
    assert isinstance(planner, RemotePlanner)
    try:
        assert planner.warm is None
        # the same error, raised here
        with pytest.raises(here.type, match=re.escape(str(here.value))):
            planner.decide(x0[:3])
        decision = planner.decide(x0)  # the child goes on serving
        assert planner.rollouts.steps_simulated > 0
        assert planner.warm is not None and len(planner.warm) > 0
        planner._process.kill()
        planner._process.join(5.0)
        with pytest.raises(RuntimeError, match="planning process"):
            planner.predict(x0, decision.action)
    finally:
        planner.close()


#: a parent that starts a planner's child, sets it deciding, prints its pid and waits
_PARENT = """
import sys, time
import numpy as np
from tamp_planner.remote import RemotePlanner
from tamp_planner.scenarios import make_scene
from tamp_planner.task import task_of
from tamp_planner.world import World
scene = make_scene("push-high", 1)
cfg = task_of(scene).config(nthread=1)
world = World(scene, cfg.physics)
planner = RemotePlanner("tampc", world, cfg, 0.075, np.random.default_rng(0))
planner._conn.send(("decide", (world.get_state(),)))
print(planner._process.pid, flush=True)
time.sleep(120)
"""


def test_a_child_whose_parent_is_killed_exits_quietly() -> None:
    """A planner node SIGKILLed leaves no planner behind: its child finishes the decision
    it is in, finds the pipe gone and exits, without a traceback on the node's stderr."""
    import os
    import signal
    import subprocess
    import sys
    import time

    parent = subprocess.Popen([sys.executable, "-c", _PARENT], stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True)
    try:
        child = int(parent.stdout.readline())
        parent.send_signal(signal.SIGKILL)
        parent.wait(10)
        deadline = time.monotonic() + 60  # a decision from scratch, on a loaded machine
        while time.monotonic() < deadline:
            try:
                os.kill(child, 0)
            except ProcessLookupError:
                break
            time.sleep(0.1)
        else:
            os.kill(child, signal.SIGKILL)
            pytest.fail("the planning child outlived its parent by 60 s")
        stderr = parent.stderr.read()  # the child's too: it shares the parent's
        assert "Traceback" not in stderr, stderr
    finally:
        parent.kill()
        parent.wait(10)
