"""The rollout team: every thread count gives the same rollouts, errors reach the caller."""

from __future__ import annotations

import threading

import mujoco
import numpy as np
import pytest

from tamp_planner.rollout import Rollouts, noise_force_scale, per_step, velocity_noise_force
from tamp_planner.team import Chunk, Team
from tamp_planner.world import World


def _mixed_lengths(world: World) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """x0, (7, 6, NU) controls and lengths 1-6 (two rows of length 4)."""
    rng = np.random.default_rng(5)
    controls = np.zeros((7, 6, 4))
    controls[..., 1] = rng.uniform(0.05, 0.4, size=(7, 6))
    controls[..., 0] = rng.uniform(-0.1, 0.1, size=(7, 6))
    return world.get_state(), controls, np.array([4, 1, 6, 2, 4, 5, 3])


@pytest.mark.parametrize("nthread", [2, 3])
def test_sequences_are_the_same_on_any_number_of_threads(push_low_world: World,
                                                         nthread: int) -> None:
    x0, controls, lengths = _mixed_lengths(push_low_world)
    one, many = Rollouts(push_low_world, 1), Rollouts(push_low_world, nthread)
    try:
        b1, s1 = one.sequences(x0, controls, lengths, 20, 30)
        bn, sn = many.sequences(x0, controls, lengths, 20, 30)
        np.testing.assert_array_equal(b1, bn)
        np.testing.assert_array_equal(s1, sn)
        # each row ran exactly its own actions plus settling, none padded to a longer one
        assert many.steps_simulated == one.steps_simulated == int((lengths * 20 + 30).sum())
    finally:
        one.close()
        many.close()


def test_sequences_equal_one_rollout_per_row(push_low_world: World) -> None:
    """Boundaries are the states at each action's end, repeated past the row's length;
    settled is the state settle_steps after the last action."""
    x0, controls, lengths = _mixed_lengths(push_low_world)
    pool = Rollouts(push_low_world, 2)
    try:
        bounds, settled = pool.sequences(x0, controls, lengths, 20, 30)
        for i, k in enumerate(lengths):
            states = pool.run(x0, per_step(controls[i: i + 1, :k], 20, 30))[0]
            np.testing.assert_array_equal(bounds[i, 0], x0)
            np.testing.assert_array_equal(bounds[i, 1: k + 1], states[np.arange(1, k + 1) * 20 - 1])
            np.testing.assert_array_equal(bounds[i, k + 1:], np.repeat(states[k * 20 - 1][None],
                                                                       6 - k, axis=0))
            np.testing.assert_array_equal(settled[i], states[-1])
    finally:
        pool.close()


class _Meeting:
    """A member's real single-thread Rollout that first waits for the other member."""

    def __init__(self, rollout, barrier: threading.Barrier, seen: set[str]) -> None:
        self._rollout, self._barrier, self._seen = rollout, barrier, seen

    def rollout(self, *args, **kwargs):
        self._seen.add(threading.current_thread().name)
        self._barrier.wait()  # both threads are inside a rollout at once, or this breaks
        return self._rollout.rollout(*args, **kwargs)

    def close(self) -> None:
        self._rollout.close()


def test_the_team_runs_tasks_on_all_its_threads_at_once(push_low_world: World) -> None:
    model = push_low_world.model
    team = Team(model, 2)
    seen: set[str] = set()
    barrier = threading.Barrier(2, timeout=10)
    team._members = [(_Meeting(r, barrier, seen), d) for r, d in team._members]
    x0 = push_low_world.get_state()[None]
    outs = [np.empty((1, 5, len(x0[0]))) for _ in range(2)]
    ctrl = np.zeros((1, 5, model.nu))
    team.run([Chunk(x0, ctrl, mujoco.mjtState.mjSTATE_CTRL.value, out) for out in outs])
    team.close()
    assert seen == {"MainThread", "rollout-1"}
    assert all(np.isfinite(out).all() for out in outs)


def test_an_error_in_a_helper_thread_reaches_the_caller_and_the_team_goes_on(
        push_low_world: World) -> None:
    model = push_low_world.model
    team = Team(model, 2)
    x0 = push_low_world.get_state()[None]
    spec = mujoco.mjtState.mjSTATE_CTRL.value
    good = Chunk(x0, np.zeros((1, 50, model.nu)), spec, np.empty((1, 50, x0.shape[1])))
    bad = Chunk(x0, np.zeros((1, 40, model.nu)), spec, "not an array")
    with pytest.raises(TypeError):
        team.run([good, bad])

    def failing() -> None:
        raise RuntimeError("noise draw failed")

    with pytest.raises(RuntimeError, match="noise draw failed"):
        team.run([good, good._replace(prepare=failing)])
    out = np.empty((1, 50, x0.shape[1]))
    team.run([good._replace(out=out), good._replace(out=out.copy())])
    assert np.isfinite(out).all()
    threads = list(team._threads)
    team.close()
    assert threads and not any(t.is_alive() for t in threads)


def test_prepare_steps_run_one_at_a_time_in_the_tasks_order(push_low_world: World) -> None:
    model = push_low_world.model
    team = Team(model, 2)
    x0 = push_low_world.get_state()[None]
    spec = mujoco.mjtState.mjSTATE_CTRL.value
    order: list[int] = []
    running = threading.Lock()

    def prepare(k: int) -> None:
        assert running.acquire(blocking=False)  # never two at once
        order.append(k)
        running.release()

    chunks = [Chunk(x0, np.zeros((1, 30 + 10 * (k % 3), model.nu)), spec,
                    np.empty((1, 30 + 10 * (k % 3), x0.shape[1])), lambda k=k: prepare(k))
              for k in range(12)]
    team.run(chunks)
    team.close()
    assert order == list(range(12))


def test_noise_drawn_chunk_by_chunk_equals_one_draw_for_the_batch(push_low_world: World) -> None:
    """A noisy batch split among threads gets the very forces of one draw for all rows."""
    w = push_low_world
    x0 = w.get_state()
    ctrl = np.tile([0.0, 0.25, 0.0, 0.0], (20, 60, 1))
    b = 0.075
    two = Rollouts(w, 2)
    noisy = two.run(x0, ctrl, b, np.random.default_rng(9))
    two.close()
    force = velocity_noise_force(noise_force_scale(w), ctrl, b, np.random.default_rng(9))
    one = Rollouts(w, 1)
    inputs = np.concatenate([ctrl, force], axis=-1)
    spec = mujoco.mjtState.mjSTATE_CTRL.value | mujoco.mjtState.mjSTATE_QFRC_APPLIED.value
    manual = np.empty_like(noisy)
    one._team.run([Chunk(np.tile(x0, (20, 1)), inputs, spec, manual)])
    one.close()
    np.testing.assert_array_equal(noisy, manual)
    assert np.ptp(noisy[:, -1, w.index.qpos0 + w.index.obj_qpos[0]]) > 0.0  # rows differ
