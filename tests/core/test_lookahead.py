"""Decide during the previous action (`tamp_planner.lookahead`): prediction, repair, charge."""

from __future__ import annotations

import time

import numpy as np
import pytest

from tamp_planner.episode import Executor, Names, rest_from, run_episode, run_loop
from tamp_planner.lookahead import (
    FIRST,
    KEPT,
    REEVALUATED,
    REPLANNED,
    SCRATCH,
    Lookahead,
    prediction_error,
    representatives,
)
from tamp_planner.planners import make_planner
from tamp_planner.scenarios import make_scene
from tamp_planner.streams import episode_streams
from tamp_planner.task import config_of
from tamp_planner.world import World


def test_prediction_error_is_the_worst_body_with_yaw_at_the_fingertips(push_high_world) -> None:
    w = push_high_world
    x0 = w.get_state()
    assert prediction_error(w, x0, x0) == 0.0
    pose = w.object_poses(x0)[0]
    moved = w.with_poses(x0, objects=[pose + [0.01, 0.0, 0.0]])
    assert prediction_error(w, x0, moved) == pytest.approx(0.01, abs=1e-9)
    turned = w.with_poses(x0, objects=[pose + [0.0, 0.0, 0.2]])
    assert prediction_error(w, x0, turned) == pytest.approx(0.2 * w.physics.noise_yaw_radius,
                                                            rel=1e-6)
    g = w.gripper_pose(x0)
    shifted = w.with_poses(x0, gripper=[g[0], g[1] + 0.03, g[2], g[3]])
    assert prediction_error(w, x0, shifted) == pytest.approx(0.03, abs=1e-9)
    # yaw wraps: -pi and pi are the same heading
    a = w.with_poses(x0, objects=[[pose[0], pose[1], np.pi - 1e-4]])
    b = w.with_poses(x0, objects=[[pose[0], pose[1], -np.pi + 1e-4]])
    assert prediction_error(w, a, b) < 1e-3


def test_the_prediction_is_the_planning_worlds_resting_state(push_high_world, cfg) -> None:
    planner = make_planner("tampc", push_high_world, cfg.replace(nthread=1), 0.0,
                           np.random.default_rng(0))
    x0 = push_high_world.get_state()
    action = np.array([0.0, 0.1, 0.0, 0.0])
    predicted = planner.predict(x0, action)
    g0, g1 = push_high_world.gripper_pose(x0), push_high_world.gripper_pose(predicted)
    assert g1[1] - g0[1] == pytest.approx(0.1 * cfg.dt, abs=0.01)  # moved dt at 0.1 m/s
    assert np.array_equal(predicted, planner.predict(x0, action))  # deterministic
    planner.close()


def _episode(cfg, b: float, planner: str = "tampc", seed: int = 1):
    return run_episode(make_scene("push-high", seed), planner, b, seed, cfg)


def test_in_a_deterministic_world_every_prepared_decision_is_kept() -> None:
    cfg = config_of(make_scene("push-high", 1), nthread=1)
    r = _episode(cfg, 0.0, "mpc")  # many slow actions
    assert r.n_actions >= 5
    assert r.repairs[0] == FIRST and r.prediction_errors_m[0] is None
    assert set(r.repairs[1:]) == {KEPT}, (r.repairs, r.prediction_errors_m)
    assert max(r.prediction_errors_m[1:]) <= cfg.lookahead_keep_m
    # the robot waited for the first decision only: the rest was hidden behind execution
    assert r.decision_times_s[0] == r.decision_compute_s[0]
    assert sum(r.decision_times_s[1:]) < 0.2 * sum(r.decision_compute_s[1:])
    assert r.planning_time_s == pytest.approx(sum(r.decision_times_s))
    assert r.planning_compute_s == pytest.approx(sum(r.decision_compute_s))
    assert len(r.decision_steps) == r.n_actions and min(r.decision_steps) > 0
    assert r.unsafe_shares == [None] * r.n_actions  # MPC samples nothing to judge


def test_under_noise_the_repair_follows_the_prediction_error() -> None:
    cfg = config_of(make_scene("push-high", 1), nthread=1)
    r = _episode(cfg, 0.075)
    for kind, err in zip(r.repairs[1:], r.prediction_errors_m[1:], strict=True):
        want = (KEPT if err <= cfg.lookahead_keep_m else
                REEVALUATED if err <= cfg.lookahead_replan_m else REPLANNED)
        assert kind == want, (r.repairs, r.prediction_errors_m)
    # every decision, kept ones too, carries the share the chance constraint judged
    assert len(r.unsafe_shares) == r.n_actions
    assert all(s is not None and 0.0 <= s <= 1.0 for s in r.unsafe_shares), r.unsafe_shares
    # always re-planning is the pipeline's worst case: every repair waits a full decision
    worst = _episode(cfg.replace(lookahead_keep_m=0.0, lookahead_replan_m=0.0), 0.075)
    assert set(worst.repairs[1:]) == {REPLANNED}


def test_with_the_pipeline_off_the_robot_waits_for_every_decision() -> None:
    cfg = config_of(make_scene("push-high", 1), nthread=1, lookahead=False)
    r = _episode(cfg, 0.075)
    assert r.repairs == [FIRST] + [SCRATCH] * (r.n_actions - 1)
    assert r.decision_times_s == r.decision_compute_s
    assert r.planning_time_s == pytest.approx(r.planning_compute_s)


class _RealTime(Executor):
    """The in-process world run at the pace of the wall clock, as a cell would be."""

    realtime = True

    def execute(self, action: np.ndarray) -> float:
        t0 = time.perf_counter()
        simulated = super().execute(action)
        time.sleep(max(0.0, simulated - (time.perf_counter() - t0)))
        return simulated


def test_over_real_time_the_next_decision_is_prepared_while_the_action_runs() -> None:
    scene = make_scene("push-high", 1)
    cfg = config_of(scene, nthread=1)
    streams = episode_streams(1)
    world = World(scene, cfg.physics)
    planner = make_planner("tampc", world, cfg, 0.075, streams.planner)
    execution = _RealTime(scene, cfg, 0.075, streams.execution)
    try:
        r = run_loop(world, planner, execution, cfg, Names.of(scene, "tampc", 0.075, 1))
    finally:
        planner.close()
        execution.close()
    assert r.n_actions >= 2
    # each wait is the wall time from the observation to the decision: the preparation
    # ran beside the (0.9 s) action, so only what was left of it is waited for
    hidden = [c - w for c, w in zip(r.decision_compute_s[1:], r.decision_times_s[1:],
                                    strict=True)]
    assert min(hidden) > 0, (r.decision_compute_s, r.decision_times_s)


def test_the_executor_says_when_the_objects_rest_within_t_rest() -> None:
    """`Executor.on_rest`: once per action, after the push and before t_rest is over, with
    the state from which every object rests (the same objects as at the action's end)."""
    scene = make_scene("push-high", 1)
    cfg = config_of(scene, nthread=1)
    execution = Executor(scene, cfg, 0.075, np.random.default_rng(0))
    heard = []
    execution.on_rest = lambda state, at_s: heard.append((state, at_s))
    try:
        executed = execution.execute(np.array([0.0, 0.2, 0.0, 0.0]))
        final = execution.observe().state
    finally:
        execution.close()
    assert len(heard) == 1
    state, at_s = heard[0]
    assert cfg.dt <= at_s < cfg.dt + cfg.t_rest <= executed
    assert rest_from(execution.world, state[None]) == 0  # at rest when observed
    assert prediction_error(execution.world, state, final) < 1e-3  # and it stayed there


def test_rest_from_is_the_start_of_the_last_resting_stretch(push_high_world) -> None:
    w = push_high_world
    still = w.get_state()
    moving = still.copy()
    moving[w.index.qvel0] = 0.5  # the object slides along x
    assert rest_from(w, np.stack([moving, still, moving, still, still])) == 3
    assert rest_from(w, np.stack([still, still])) == 0
    assert rest_from(w, np.stack([still, moving])) is None


RATE = 67_600.0  #: steps/s: the bench's 1-thread tampc/push-high (results/study-final)


def _decisions(cfg, seed: int = 1, b: float = 0.075) -> list[dict]:
    """The decisions' info of TAMPC's push-high episode `seed` (in-process), each with
    its wait on the work clock at RATE (work_s) and the action before it (executed_s)."""
    scene = make_scene("push-high", seed)
    streams = episode_streams(seed)
    world = World(scene, cfg.physics)
    planner = make_planner("tampc", world, cfg, b, streams.planner)
    execution = Executor(scene, cfg, b, streams.execution)
    infos: list[dict] = []
    executed = [0.0]

    def heard(decision, obs, progress) -> None:
        infos.append(dict(decision.info, work_s=progress.work[-1],
                          executed_s=progress.execution_s - executed[0]))
        executed[0] = progress.execution_s

    try:
        run_loop(world, planner, execution, cfg, Names.of(scene, "tampc", b, seed),
                 on_decision=heard, work_rate=RATE)
    finally:
        planner.close()
        execution.close()
    return infos


def test_repaired_at_rest_the_wait_is_what_the_repair_outlasts_the_action_by() -> None:
    """On the work clock (steps at RATE, the same on any load): a repair begun at rest,
    once prepared, is waited for only where it outlasts the action."""
    cfg = config_of(make_scene("push-high", 1), nthread=1)
    at_rest = _decisions(cfg.replace(lookahead_at_rest=True))
    assert at_rest[0].get("rest_s") is None and at_rest[0]["repair"] == FIRST
    later = at_rest[1:]
    assert len(later) >= 2
    for info in later:  # observed at rest, after the push and before t_rest's end
        assert cfg.dt <= info["rest_s"] < cfg.dt + cfg.t_rest, info
        prepared, repair = info["prepared_steps"] / RATE, info["steps"] / RATE
        repair -= prepared
        assert info["work_s"] == pytest.approx(
            max(0.0, max(prepared, info["rest_s"]) + repair - info["executed_s"]))
    repaired = [i for i in later if i["repair"] != KEPT]
    assert repaired, [i["repair"] for i in later]
    assert any(i["work_s"] == 0.0 for i in repaired), [(i["repair"], i["work_s"]) for i in repaired]
    after = _decisions(cfg.replace(lookahead_at_rest=False))  # at t_rest's end: in full
    assert all(i.get("rest_s") is None for i in after)
    assert min(i["work_s"] for i in after[1:] if i["repair"] != KEPT) > 0.0
    assert sum(i["work_s"] for i in later) < sum(i["work_s"] for i in after[1:])


def test_a_pipeline_needs_a_start_before_a_finish(push_high_world, cfg) -> None:
    planner = make_planner("mpc", push_high_world, cfg.replace(nthread=1), 0.0,
                           np.random.default_rng(0))
    with Lookahead(planner, 0.0, 0.0, realtime=True) as pipe, pytest.raises(RuntimeError):
        pipe.finish(push_high_world.get_state(), 1.0)
    planner.close()


def test_representatives_are_the_prediction_then_one_per_cluster_of_outcomes(
        push_high_world) -> None:
    w = push_high_world
    x0 = w.get_state()
    pose = w.object_poses(x0)[0]
    near = [w.with_poses(x0, objects=[pose + [0.01, 0.0, 0.0]])] * 12
    far = [w.with_poses(x0, objects=[pose + [-0.03, 0.02, 0.0]])] * 8
    outcomes = np.array(near + far)
    reps = representatives(w, x0, outcomes, 3)
    assert np.array_equal(reps[0], x0)  # the predicted state first
    assert len(reps) == 3
    # one in each cluster: every outcome is then one of them
    assert max(min(prediction_error(w, r, o) for r in reps) for o in outcomes) < 1e-9
    # where the outcomes are all the prediction (b = 0), nothing more is worth preparing
    assert len(representatives(w, x0, np.array([x0] * 20), 4)) == 1
    assert len(representatives(w, x0, outcomes, 1)) == 1
    assert len(representatives(w, x0, outcomes[:0], 3)) == 1


def _prepared_for(planner, prepare: int, observed_index: int | None = None):
    """A TAMPC decision from push-high's start, its next one prepared `prepare` times and
    repaired at the sampled outcome farthest from the prediction (or observed_index)."""
    w = planner.world
    x0 = w.get_state()
    first = planner.decide(x0)
    outcomes = first.samples[first.chosen]
    predicted = planner.predict(x0, first.action)
    far = observed_index if observed_index is not None else int(np.argmax(
        [prediction_error(w, predicted, o) for o in outcomes]))
    pipe = Lookahead(planner, 0.002, 0.05, realtime=False, prepare=prepare)
    pipe.start(x0, first.action, None, outcomes)
    decision = pipe.finish(outcomes[far], 1.0)
    pipe.close()
    return decision, prediction_error(w, predicted, outcomes[far])


def test_prepared_for_the_distribution_the_nearest_decision_is_repaired(push_high_world,
                                                                        cfg) -> None:
    def planner():
        return make_planner("tampc", push_high_world, cfg.replace(nthread=1), 0.1,
                            np.random.default_rng(3))

    one = planner()
    single, error_to_prediction = _prepared_for(one, 1)
    one.close()
    assert single.info["prepared"] == 1 and single.info["prepared_index"] == 0
    assert single.info["prediction_error_m"] == pytest.approx(error_to_prediction)
    four = planner()
    several, error_same = _prepared_for(four, 4)
    four.close()
    assert error_same == pytest.approx(error_to_prediction)  # the same first decision
    assert 2 <= several.info["prepared"] <= 4
    # the farthest outcome is nearer one of the representatives than the prediction
    assert several.info["prepared_index"] > 0
    assert several.info["prediction_error_m"] < error_to_prediction
    # every prepared decision's work is charged: more steps than one preparation's
    assert several.info["prepared_steps"] > single.info["prepared_steps"]


def test_over_real_time_only_the_decisions_that_fit_in_the_action_are_prepared(
        push_high_world, cfg) -> None:
    planner = make_planner("tampc", push_high_world, cfg.replace(nthread=1), 0.1,
                           np.random.default_rng(3))
    x0 = push_high_world.get_state()
    first = planner.decide(x0)
    with Lookahead(planner, 0.002, 0.05, realtime=True, prepare=4) as pipe:
        pipe.start(x0, first.action, None, first.samples[first.chosen])
        # the first action: no action before it says how long one lasts
        decision = pipe.finish(first.samples[first.chosen, 0], 60.0)
        assert decision.info["prepared"] == 1  # the prediction's decision only
        # after an action of 60 s, a second as long leaves time for all four
        pipe.start(x0, first.action, None, first.samples[first.chosen])
        while not pipe._pending.done():  # (the observation would stop it)
            time.sleep(0.05)
        again = pipe.finish(first.samples[first.chosen, 0], 60.0)
        assert again.info["prepared"] == 4
    planner.close()


def test_over_real_time_the_first_decision_is_begun_from_the_scene(push_high_world,
                                                                   cfg) -> None:
    """lookahead_first_from_scene: begun before anything is observed, from the scene's own
    state, the first decision is repaired for the observation like a prepared one: kept
    where the scene is as observed, re-evaluated where its object is 3 cm off. Off, or
    in-process, nothing is begun and the first decision is made from scratch."""
    planner = make_planner("tampc", push_high_world, cfg.replace(nthread=1), 0.075,
                           np.random.default_rng(0))
    world, x0 = push_high_world, push_high_world.get_state()
    off = world.with_poses(x0, objects=world.object_poses(x0) + np.array([0.03, 0.0, 0.0]))
    try:
        with Lookahead(planner, 0.002, 0.05, realtime=True) as pipe:
            pipe.anticipate(x0)
            while not pipe._pending.done():  # the episode starting meanwhile
                time.sleep(0.01)
            kept = pipe.first(x0)
            assert kept.info["repair"] == FIRST and kept.info["anticipated"] == KEPT
            assert kept.info["prediction_error_m"] == 0.0
            assert kept.info["steps"] == kept.info["prepared_steps"] > 0
            assert kept.info["wait_s"] < 0.5 * kept.info["compute_s"]  # made before it
            pipe.anticipate(x0)
            moved = pipe.first(off)
            assert moved.info["anticipated"] == REEVALUATED
            assert moved.info["prediction_error_m"] == pytest.approx(0.03, abs=1e-6)
            assert moved.info["steps"] > moved.info["prepared_steps"]  # the repair's too
        with Lookahead(planner, 0.002, 0.05, realtime=False) as pipe:
            pipe.anticipate(x0)  # in-process: nothing starts before the observation
            assert pipe._pending is None
            assert "anticipated" not in pipe.first(x0).info
    finally:
        planner.close()
    unset = make_planner("tampc", world, cfg.replace(nthread=1,
                                                     lookahead_first_from_scene=False),
                         0.075, np.random.default_rng(0))
    try:
        with Lookahead(unset, 0.002, 0.05, realtime=True) as pipe:
            pipe.anticipate(x0)
            assert pipe._pending is None
            assert pipe.first(x0).info["prediction_error_m"] is None
    finally:
        unset.close()
