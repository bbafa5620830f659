"""Parameter uncertainty in the samples: a prior's model variants (`tamp_planner.prior`)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from tamp_planner.config import PlannerConfig
from tamp_planner.planners import make_planner
from tamp_planner.prior import VariantRollouts, load_prior
from tamp_planner.reality import RealityError
from tamp_planner.rollout import Rollouts
from tamp_planner.world import NU, World


def _prior(tmp_path: Path, text: str) -> str:
    path = tmp_path / "prior.yaml"
    path.write_text(text)
    return str(path)


def test_a_prior_states_the_model_only(tmp_path: Path) -> None:
    prior = load_prior(_prior(tmp_path, "friction_scale: [0.5, 1.0]\nmass_scale: [1, 1.5]\n"))
    assert prior.friction_scale == (0.5, 1.0) and prior.mass_scale == (1.0, 1.5)
    for field in ("b: 0.1", "mocap_noise_m: 0.002", "command_latency_s: 0.03"):
        with pytest.raises(RealityError, match="not part of the planner's model"):
            load_prior(_prior(tmp_path, field + "\n"))
    with pytest.raises(RealityError, match="friction_scale"):
        load_prior(_prior(tmp_path, "friction_scale: [1.0]\n"))


def test_sample_j_runs_in_variant_j_mod_n(push_high_world: World, tmp_path: Path) -> None:
    prior = load_prior(_prior(tmp_path, "friction_scale: [0.3, 0.5]\nmass_scale: [1, 2]\n"))
    nominal = Rollouts(push_high_world, 1)
    variants = VariantRollouts(push_high_world, prior, 3, np.random.default_rng(0), 1, nominal)
    try:
        frictions = [d["friction"][0] for d in variants.draws]
        assert len(set(frictions)) == 3
        assert all(0.3 * push_high_world.scene.objects[0].friction <= f
                   <= 0.5 * push_high_world.scene.objects[0].friction for f in frictions)
        x0 = push_high_world.get_state()
        push = np.zeros((7, 1, NU))
        push[:, 0, 1] = 0.3  # the gripper towards the object, faster than the rest
        ones = np.ones(7, dtype=int)
        _, settled = variants.sequences(x0, push, ones, 50, 40, 0.0, np.random.default_rng(1))
        for j in range(7):  # deterministic (b = 0): row j is variant j % 3's own rollout
            _, alone = variants.pools[j % 3].sequences(x0, push[j:j + 1], ones[:1], 50, 40)
            np.testing.assert_array_equal(settled[j], alone[0])
        assert not np.array_equal(settled[0], settled[1])  # the variants differ
        assert nominal.steps_simulated == 7 * 90  # the variants' steps count in the planner's
    finally:
        variants.close()
        nominal.close()


def test_a_planner_with_a_prior_samples_its_variants_and_is_reproducible(
        push_high_world: World, cfg: PlannerConfig, tmp_path: Path) -> None:
    with_prior = dataclasses.replace(cfg, param_prior=_prior(
        tmp_path, "friction_scale: [0.5, 1.0]\nmass_scale: [1.0, 1.5]\n"), param_variants=2)
    x0 = push_high_world.get_state()
    runs = []
    cfg = dataclasses.replace(cfg, param_prior="none")
    for c in (cfg, with_prior, with_prior):
        planner = make_planner("tampc", World(push_high_world.scene), c, 0.075,
                               np.random.default_rng(4))
        runs.append(planner.decide(x0))
        assert (planner.sample_pool is planner.rollouts) == (c is cfg)
        planner.close()
    plain, first, again = runs
    np.testing.assert_array_equal(first.samples, again.samples)  # the same seed, the same
    assert not np.array_equal(plain.samples, first.samples)


def test_a_bad_prior_is_refused_when_the_planner_starts(push_high_world: World,
                                                        cfg: PlannerConfig) -> None:
    for name in ("worn", "lab"):  # a reality preset is not a prior: it has a b, noise, ...
        with pytest.raises(RealityError, match=f"unknown prior '{name}' .priors: centred"):
            make_planner("tampc", push_high_world, dataclasses.replace(cfg, param_prior=name),
                         0.075, np.random.default_rng(0))
    with pytest.raises(ValueError, match="param_variants"):
        dataclasses.replace(cfg, param_variants=0)


def test_the_default_prior_is_the_named_centred_one_and_none_is_the_papers_model(
        cfg: PlannerConfig) -> None:
    assert cfg.param_prior == "centred" and cfg.prior == "centred"
    assert dataclasses.replace(cfg, param_prior="none").prior is None
    assert dataclasses.replace(cfg, param_prior="").prior is None
    with pytest.raises(ValueError, match="param_prior"):
        dataclasses.replace(cfg, param_prior=None)


def test_the_named_centred_prior_is_the_committed_file() -> None:
    from_file = load_prior(str(Path(__file__).parents[2] / "results/risk/priors/centred.yaml"))
    assert dataclasses.replace(load_prior("centred"), name="") == \
        dataclasses.replace(from_file, name="")


def test_mpc_samples_no_outcomes_and_builds_no_variants(push_high_world: World,
                                                       cfg: PlannerConfig) -> None:
    mpc = make_planner("mpc", push_high_world, cfg, 0.075, np.random.default_rng(0))
    assert cfg.prior == "centred" and mpc.sample_pool is mpc.rollouts
    mpc.close()
