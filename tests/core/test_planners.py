"""Alg. 1 and the baselines: what each planner considers and chooses."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tamp_planner.actions import recovery_route
from tamp_planner.config import PlannerConfig
from tamp_planner.episode import Executor, run_episode
from tamp_planner.planners import TAMPC, make_planner
from tamp_planner.scenarios import make_scene
from tamp_planner.task import config_of
from tamp_planner.world import World


def test_tampc_considers_fast_and_slow_and_uampc_only_slow(push_low_world: World,
                                                          cfg: PlannerConfig) -> None:
    x0 = push_low_world.get_state()
    paper = cfg.replace(risk_unsafe_share=1.0, param_prior="none")  # Alg. 1 line 10 alone
    tampc = make_planner("tampc", push_low_world, paper, 0.075, np.random.default_rng(0))
    d = tampc.decide(x0)
    assert d.candidates.lengths.tolist() == [1, 4, 6, 8, 10]
    assert d.samples.shape[:2] == (5, cfg.q_samples)
    assert d.chosen == int(np.argmin(d.values))
    tampc.close()
    uampc = make_planner("uampc", World(push_low_world.scene), cfg, 0.075,
                         np.random.default_rng(0))
    d2 = uampc.decide(x0)
    assert d2.candidates.lengths.tolist() == [10] * 5
    assert d2.speed < d.speed
    uampc.close()


def test_tampc_reuses_the_rest_of_the_winner(push_high_world: World, cfg: PlannerConfig) -> None:
    planner = make_planner("tampc", push_high_world, cfg, 0.075, np.random.default_rng(1))
    x0 = push_high_world.get_state()
    first = planner.decide(x0)
    n = int(first.candidates.lengths[first.chosen])
    rest = first.candidates.controls[first.chosen, 1:n]
    second = planner.decide(x0)
    if n > 1:
        assert second.candidates.lengths[0] == n - 1
    else:
        assert second.candidates.lengths.tolist() == [1, 4, 6, 8, 10]
    assert rest.shape[0] == n - 1
    planner.close()


def test_mpc_is_quasi_static_reaches_the_goal_and_is_warm_started(push_low_world: World,
                                                                  cfg: PlannerConfig) -> None:
    planner = make_planner("mpc", push_low_world, cfg, 0.075, np.random.default_rng(0))
    x0 = push_low_world.get_state()
    waypoints, _ = planner.task.path(push_low_world, x0)
    length = float(np.linalg.norm(np.diff(waypoints, axis=0), axis=1).sum())
    reach = math.ceil(length / (cfg.mpc_speed * cfg.dt))  # the horizon covers the path
    d = planner.decide(x0)
    assert cfg.mpc_horizon == 0 and d.candidates.lengths.tolist() == [reach]
    assert reach * cfg.mpc_speed * cfg.dt >= length > 0.2
    assert d.samples.shape[1] == 0  # no evaluation under uncertainty
    assert d.speed < 3 * cfg.mpc_speed
    d2 = planner.decide(x0)  # warm start: previous rest plus a repeat of its last action
    assert d2.candidates.lengths.tolist() == [reach]
    capped = make_planner("mpc", push_low_world, cfg.replace(mpc_horizon=10), 0.075,
                          np.random.default_rng(0))
    assert capped.decide(x0).candidates.lengths.tolist() == [10]  # a fixed count: at most
    planner.close()
    capped.close()


def test_mpc_stays_slow(push_low_world: World, cfg: PlannerConfig) -> None:
    planner = make_planner("mpc", push_low_world, cfg, 0.0, np.random.default_rng(0))
    fast = np.zeros((5, 4))
    fast[:, 0] = 0.5  # a warm start 10x the ceiling is scaled down to it
    planner._warm = fast
    assert 0 < planner.decide(push_low_world.get_state()).speed <= cfg.mpc_max_speed + 1e-9
    planner.close()


def test_a_fresh_sequence_rescues_mpc_from_a_warm_start_that_stalls_short_of_the_goal(
        ) -> None:
    # Tuning scene 15 at b = 0: the warm start ended 5 mm short of the goal, its cost below
    # c_thresh, and crept there until the time ran out; the fresh sequence beside it wins.
    scene = make_scene("push-high", 15)
    cfg = config_of(scene)
    alone = run_episode(scene, "mpc", 0.0, 15, cfg.replace(mpc_fresh=False), time_limit_s=40)
    assert not alone.success and alone.failure == "timeout"
    assert alone.final_goal_distance_m < 0.01
    rescued = run_episode(scene, "mpc", 0.0, 15, cfg, time_limit_s=40)
    assert rescued.success


def test_at_b0_the_planning_world_predicts_the_execution_world(cfg: PlannerConfig) -> None:
    scene = make_scene("push-high", 4)
    world = World(scene)
    cfg = cfg.replace(param_prior="none")  # the model alone (a prior's variants differ)
    planner = make_planner("tampc", world, cfg, 0.0, np.random.default_rng(0))
    x0 = world.get_state()
    d = planner.decide(x0)
    executor = Executor(scene, cfg, 0.0, np.random.default_rng(99))
    bounds, _ = executor.rollouts.sequences(x0, d.action[None, None], np.ones(1, int),
                                            cfg.steps_per_action, 0)
    predicted = d.candidates.boundaries[d.chosen, 1]
    np.testing.assert_allclose(world.object_poses(bounds[0, 1]), world.object_poses(predicted),
                               atol=1e-6)
    # and the b = 0 evaluation samples are all the same next state
    assert np.ptp(d.samples[d.chosen], axis=0).max() < 1e-9
    planner.close()
    executor.close()


def test_unknown_planner_is_rejected(push_low_world: World, cfg: PlannerConfig) -> None:
    with pytest.raises(ValueError, match="unknown planner"):
        make_planner("rrt", push_low_world, cfg, 0.0, np.random.default_rng(0))


def test_successive_halving_spends_the_samples_on_the_candidates_in_contention(
        push_high_world: World, cfg: PlannerConfig) -> None:
    x0 = push_high_world.get_state()
    first = np.array([[0.0, v, 0.0, 0.0] for v in (0.05, 0.1, 0.2, 0.4, 0.8)])
    rest = np.array([3.0, 2.0, 1.0, 0.0, 0.0])  # the values beyond the first action
    cfg = cfg.replace(param_prior="none")  # the nominal model's costs, as made up above
    plain = make_planner("tampc", push_high_world, cfg.replace(q_halving=False), 0.075,
                         np.random.default_rng(0))
    halving = make_planner("tampc", push_high_world, cfg.replace(q_halving=True), 0.075,
                           np.random.default_rng(0), plain.rollouts)
    s0 = plain.rollouts.steps_simulated
    _, full, every = plain.evaluate_first_actions(x0, first, rest)
    s1 = plain.rollouts.steps_simulated
    mean, samples, eligible = halving.evaluate_first_actions(x0, first, rest)
    s2 = plain.rollouts.steps_simulated
    assert every.all() and full.shape == samples.shape and np.isfinite(samples).all()
    # Q = 20: 5 each, then 3 candidates to 10, then 2 to 20: 60 outcomes instead of 100
    assert (s2 - s1) == pytest.approx(0.6 * (s1 - s0))
    assert eligible.sum() == 2
    # the slow first actions carry the most cost beyond them: they drop out
    assert not eligible[:2].any()
    assert np.argmin(mean + rest) in np.flatnonzero(eligible)
    plain.close()


def _samples_at(world: World, xs: list[list[float]]) -> np.ndarray:
    """(N, Q, nstate) sampled states with the object at x (m) on the strip's centre line."""
    x0 = world.get_state()
    y = float(world.object_positions(x0)[0, 1])
    return np.array([[world.with_poses(x0, objects=np.array([[x, y, 0.0]])) for x in row]
                     for row in xs])


def test_the_chance_constraint_passes_over_a_cheaper_candidate_whose_samples_leave_the_safe_zone(
        push_high_world: World, cfg: PlannerConfig) -> None:
    x0 = push_high_world.get_state()
    still = np.zeros((3, 4))  # no motion: no confirmation samples either
    # the strip's safe zone ends at |x| = 0.075: candidate 0 sends 1 sample of 20 to 0.09,
    # candidate 1 sends 5 there, candidate 2 none; candidate 0 is the cheapest
    samples = _samples_at(push_high_world, [[0.09] + [0.0] * 19, [0.09] * 5 + [0.0] * 15,
                                            [0.0] * 20])
    values, eligible = np.array([1.0, 2.0, 3.0]), np.ones(3, dtype=bool)
    paper = make_planner("tampc", push_high_world, cfg.replace(risk_unsafe_share=1.0), 0.075,
                         np.random.default_rng(0))
    assert paper.screen(x0, still, values, samples, eligible) == (0, 0.05)
    safe = make_planner("tampc", push_high_world, cfg.replace(risk_unsafe_share=0.0), 0.075,
                        np.random.default_rng(0), paper.rollouts)
    assert safe.screen(x0, still, values, samples, eligible) == (2, 0.0)
    # a candidate successive halving eliminated may be chosen when no survivor qualifies
    assert safe.screen(x0, still, values, samples, np.array([True, True, False]))[0] == 2
    # none qualifies: the least risky
    risky = samples.copy()
    risky[2, :10] = risky[1, 0]
    assert safe.screen(x0, still, values, risky, eligible) == (0, 0.05)
    paper.close()


def test_confirmation_samples_a_fast_push_again_and_rejects_it_when_it_leaves_the_strip(
        push_high_world: World, cfg: PlannerConfig) -> None:
    x0 = push_high_world.get_state()
    # candidate 0: 0.6 m/s sideways, off the strip; its Q samples (made up) all look safe;
    # candidate 1: 0.05 m/s along the strip, safe
    first = np.array([[0.6, 0.0, 0.0, 0.0], [0.0, 0.05, 0.0, 0.0]])
    samples = _samples_at(push_high_world, [[0.0] * 20, [0.0] * 20])
    values, eligible = np.array([1.0, 2.0]), np.ones(2, dtype=bool)
    planner = make_planner("tampc", push_high_world,
                           cfg.replace(risk_unsafe_share=0.0, risk_confirm_samples=50.0),
                           0.075, np.random.default_rng(0))
    s0 = planner.rollouts.steps_simulated
    chosen, share = planner.screen(x0, first, values, samples, eligible)
    assert chosen == 1 and share == 0.0
    # 50 per m/s: up to 30 more outcomes of dt + t_rest for candidate 0 in 4 batches, and
    # its first batch (8) already leaves the strip; then all 3 of candidate 1's (2.5 rounded up)
    outcomes = (planner.rollouts.steps_simulated - s0) / (cfg.steps_per_action + cfg.settle_steps)
    assert outcomes == 8 + 3
    planner.close()


@pytest.mark.parametrize("near, outcomes, chosen", [(0.02, 0, 0), (0.1, 8 + 3, 1)])
def test_confirmation_samples_only_near_an_edge(push_high_world: World, cfg: PlannerConfig,
                                                near: float, outcomes: int,
                                                chosen: int) -> None:
    """risk_confirm_near_m: the fast push of the test above, whose made-up Q samples end
    on the centre line (0.075 m inside the strip's safe zone sideways, about 0.05 m from
    its near end), is confirmed only where the band reaches them; unconfirmed, it is
    chosen: that is the setting's risk."""
    x0 = push_high_world.get_state()
    first = np.array([[0.6, 0.0, 0.0, 0.0], [0.0, 0.05, 0.0, 0.0]])
    samples = _samples_at(push_high_world, [[0.0] * 20, [0.0] * 20])
    planner = make_planner("tampc", push_high_world,
                           cfg.replace(risk_unsafe_share=0.0, risk_confirm_samples=50.0,
                                       risk_confirm_near_m=near),
                           0.075, np.random.default_rng(0))
    s0 = planner.rollouts.steps_simulated
    got, share = planner.screen(x0, first, np.array([1.0, 2.0]), samples,
                                np.ones(2, dtype=bool))
    assert (got, share) == (chosen, 0.0)
    done = (planner.rollouts.steps_simulated - s0) / (cfg.steps_per_action + cfg.settle_steps)
    assert done == outcomes
    planner.close()


def _in_margin(x: float, y_from_start: float = 0.0) -> tuple[World, np.ndarray]:
    """push-high seed 0's world and a state with its object at x (m; the safe zone ends at
    0.075, the strip at 0.125), y_from_start further along, the gripper behind it."""
    scene = make_scene("push-high", 0)
    world = World(scene, config_of(scene).physics)
    x0 = world.get_state()
    y = float(world.object_positions(x0)[0, 1]) + y_from_start
    return world, world.with_poses(x0, objects=np.array([[x, y, 0.0]]),
                                   gripper=[x, y - 0.13, 0.0, 0.05])


def test_from_the_margin_the_fallback_keeps_the_object_on_the_table_by_pushing_slower(
        ) -> None:
    """No candidate can keep the object in the safe zone (it starts in the margin, 1.5 cm
    in): the fallback judges drops instead. The cheapest push, 0.7 m/s along the strip,
    looks safe on its Q samples but its confirmation samples throw the object off (about 4%
    of its outcomes at this speed): a slower version of it is chosen."""
    world, x0 = _in_margin(0.09)
    cfg = config_of(world.scene)
    first = np.array([[0.03, 0.7, 0.0, 0.0]])
    planner = make_planner("tampc", world, cfg, 0.075, np.random.default_rng(0))
    _, samples = planner._sample_first(x0, first, cfg.q_samples)
    assert (planner.unsafe_share(samples) == 1.0).all()  # all in the margin
    chosen, action, drawn, info = planner.fallback(x0, first, np.zeros(1), np.zeros(1), samples)
    assert chosen == 0 and info["fallback_scale"] < 1.0 and info["drop_share"] == 0.0
    assert np.allclose(action, first[0] * info["fallback_scale"])
    assert planner.unsafe_share(drawn, -world.scene.safe_margin) == 0.0
    planner.close()


def test_the_fallback_judges_an_option_over_at_least_risk_fallback_samples() -> None:
    """A slow push from the margin that keeps the object on the table: accepted at its own
    speed either way, after its Q samples and 400 per m/s more (20 at 0.05 m/s), or after
    as many more as make risk_fallback_samples (80 more for 100). Before judging, the
    fallback draws Q samples of each slower version (2 x 20)."""
    world, x0 = _in_margin(0.09)
    first = np.array([[0.0, 0.05, 0.0, 0.0]])
    drawn_rows = {}
    for at_least in (0, 100):
        cfg = config_of(world.scene).replace(risk_fallback_samples=at_least)
        planner = make_planner("tampc", world, cfg, 0.075, np.random.default_rng(0))
        _, samples = planner._sample_first(x0, first, cfg.q_samples)
        s0 = planner.rollouts.steps_simulated
        _, action, _, info = planner.fallback(x0, first, np.zeros(1), np.zeros(1), samples)
        assert info["fallback_scale"] == 1.0 and info["drop_share"] == 0.0
        drawn_rows[at_least] = ((planner.rollouts.steps_simulated - s0)
                                / (cfg.steps_per_action + cfg.settle_steps))
        planner.close()
    assert drawn_rows == {0: 40 + 20, 100: 40 + 80}


def test_the_fallback_tries_the_fastest_first_or_by_value_alone() -> None:
    """The same slow push from the margin, safe at every speed, whose own value is made
    the worst: tried fastest first it is taken as it is; by value alone (the rest of its
    sequence costing nothing) one of its slower versions, judged by its samples' cost."""
    world, x0 = _in_margin(0.09)
    first = np.array([[0.0, 0.05, 0.0, 0.0]])
    scales = {}
    for order in ("speed", "value"):
        cfg = config_of(world.scene).replace(risk_fallback_order=order)
        planner = make_planner("tampc", world, cfg, 0.075, np.random.default_rng(0))
        _, samples = planner._sample_first(x0, first, cfg.q_samples)
        _, _, _, info = planner.fallback(x0, first, np.array([1e6]), np.zeros(1), samples)
        scales[order] = info["fallback_scale"]
        planner.close()
    assert scales["speed"] == 1.0 and scales["value"] in TAMPC.FALLBACK_SCALES
    with pytest.raises(ValueError, match="risk_fallback_order"):
        config_of(world.scene).replace(risk_fallback_order="fastest")


def test_the_recovery_route_goes_back_to_the_centre_line_only_from_the_margin() -> None:
    """From the margin: at 45 degrees to the strip's centre line, towards the goal, then to
    the goal. None from the safe zone, or where the goal is nearer than that point."""
    world, x0 = _in_margin(0.1)
    route = recovery_route(world, x0)
    obj = world.object_positions(x0)[0, :2]
    assert route is not None and np.allclose(route[0], obj)
    assert np.allclose(route[1], [0.0, obj[1] + 0.1]) and np.allclose(route[2], [0.0, 0.15])
    assert recovery_route(*_in_margin(0.05)) is None  # inside the safe zone
    assert recovery_route(*_in_margin(-0.1, 0.3)) is None  # the goal is 0.05 m further on


def test_risk_recovery_adds_candidates_only_in_the_margin() -> None:
    """risk_recovery = 2: two more candidates where the object is in the margin, of n_min
    and n_max actions, whose paths first push it inward (the gripper goes round to its
    outer side); none from the safe zone; none with the setting at 0."""
    world, x0 = _in_margin(0.1)
    cfg = config_of(world.scene)
    plain = make_planner("tampc", world, cfg, 0.075, np.random.default_rng(0))
    recovering = make_planner("tampc", world, cfg.replace(risk_recovery=2), 0.075,
                              np.random.default_rng(0), plain.rollouts)
    base = plain._candidates(x0)
    more = recovering._candidates(x0)
    assert len(base) == cfg.n_candidates and len(more) == cfg.n_candidates + 2
    assert all(np.array_equal(a, b) for a, b in zip(base, more, strict=False))
    assert [len(c) for c in more[-2:]] == [cfg.n_min, cfg.n_max]
    path, facing = recovering.task.recovery_path(world, x0)
    assert path[:, 0].max() > 0.1 and facing[0] < 0  # round the outer side, then inward
    _, inside = _in_margin(0.05)
    assert len(recovering._candidates(inside)) == cfg.n_candidates
    plain.close()


def test_at_b0_no_confirmation_samples_are_drawn(push_high_world: World,
                                                 cfg: PlannerConfig) -> None:
    """Without noise and without a prior every sample is the same outcome: the screen
    draws no confirmation samples (they would repeat the Q samples' verdict), and still
    rejects a push whose samples leave the safe zone. With noise, or with a prior's
    variants at b = 0, it draws them."""
    x0 = push_high_world.get_state()
    first = np.array([[0.0, 0.5, 0.0, 0.0], [0.0, 0.1, 0.0, 0.0]])
    samples = _samples_at(push_high_world, [[0.09] * 20, [0.0] * 20])
    cfg = cfg.replace(risk_unsafe_share=0.0)
    planner = make_planner("tampc", push_high_world, cfg.replace(param_prior="none"), 0.0,
                           np.random.default_rng(0))
    s0 = planner.rollouts.steps_simulated
    assert planner.screen(x0, first, np.array([1.0, 2.0]), samples,
                          np.ones(2, dtype=bool)) == (1, 0.0)
    assert planner.rollouts.steps_simulated == s0
    noisy = make_planner("tampc", push_high_world, cfg.replace(param_prior="none"), 0.075,
                         np.random.default_rng(0), planner.rollouts)
    noisy.screen(x0, first, np.array([1.0, 2.0]), samples, np.ones(2, dtype=bool))
    s1 = planner.rollouts.steps_simulated
    assert s1 > s0  # with noise, candidate 1 is confirmed
    varied = make_planner("tampc", push_high_world, cfg.replace(param_prior="centred"), 0.0,
                          np.random.default_rng(0), planner.rollouts)
    varied.screen(x0, first, np.array([1.0, 2.0]), samples, np.ones(2, dtype=bool))
    assert planner.rollouts.steps_simulated > s1  # and with the prior's variants at b = 0
    varied.sample_pool.close()
    planner.close()


def test_a_re_evaluation_judges_only_the_best_prepared_candidates_when_they_are_safe(
        push_high_world: World, cfg: PlannerConfig) -> None:
    """lookahead_reevaluate_top=2: from an observed state 5 mm off the predicted one, only the
    two prepared candidates of least value are judged again, and one of them is chosen."""
    planner = make_planner("tampc", push_high_world, cfg.replace(lookahead_reevaluate_top=2),
                           0.075, np.random.default_rng(1))
    x0 = push_high_world.get_state()
    prepared = planner.decide(x0)
    assert len(prepared.candidates.lengths) > 2
    best = np.argsort(prepared.values, kind="stable")[:2]
    gripper = push_high_world.gripper_pose(x0)
    observed = push_high_world.with_poses(x0, gripper=[gripper[0] + 0.005, *gripper[1:]])
    again = planner.reevaluate(prepared, observed)
    assert np.array_equal(again.candidates.controls, prepared.candidates.controls[best])
    assert again.info["unsafe_share"] <= cfg.risk_unsafe_share
    assert np.array_equal(again.action, again.candidates.controls[again.chosen, 0])
    planner.close()


def test_a_re_evaluation_judges_every_candidate_where_the_best_are_unsafe(
        push_high_world: World, cfg: PlannerConfig) -> None:
    """Where none of the best two meets the chance constraint (here: a safe zone shrunk
    to nothing by a 20 cm risk buffer), all the prepared candidates are judged again, so
    that the fallback has every one of them."""
    cfg = cfg.replace(lookahead_reevaluate_top=2, risk_buffer_m=0.2)
    planner = make_planner("tampc", push_high_world, cfg, 0.075, np.random.default_rng(1))
    x0 = push_high_world.get_state()
    prepared = planner.decide(x0)
    n = len(prepared.candidates.lengths)
    assert n > 2 and prepared.info["unsafe_share"] > cfg.risk_unsafe_share
    again = planner.reevaluate(prepared, x0)
    assert len(again.candidates.lengths) == n and "fallback_scale" in again.info
    planner.close()
