"""Parameter uncertainty in the samples (beyond the paper): a prior over the cell's model.

The planner's only uncertainty in Eq. 11 is velocity noise. A real cell's errors are also
parameters: friction and mass off by a third, an object a little larger, its centre of mass
off centre. A prior states what a lab knows about them, as data in the style of a reality
(`tamp_planner.reality`): the model fields `friction_scale`, `mass_scale`,
`table_friction_scale`, `size_error_m` and `com_offset_m` (a reality's other fields, its b
and its sensing and command errors, are not part of the planner's model and are refused
here). The planner draws `PlannerConfig.param_variants` model variants from it once, at
its start, and its Q samples of a first action (`TAMPC._sample_first`, and the chance
constraint's confirmation samples) go round the variants: sample j runs in variant j mod V.
The optimizer's rollouts and the deterministic values beyond the first action keep the
nominal model.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .reality import PRESETS, Reality, RealityError, draw, load_reality
from .rollout import Rollouts
from .world import World

#: a reality's fields that are not the planner's model (refused in a prior)
NOT_MODEL = ("b", "mocap_noise_m", "mocap_noise_rad", "mocap_latency_s", "command_latency_s")


#: Named priors. "centred": a prior that knows only the size of the model's errors, not
#: their sign: friction (object's and table's) and mass within a third of the model's
#: either way, 3 mm of size error, the centre of mass up to 1 cm off (the `lab` reality's
#: model fields; Yu et al. 2016 measure 10-30% variation of planar pushing friction).
PRIORS: dict[str, Reality] = {
    "centred": Reality("centred", (0.67, 1.33), (0.67, 1.33), 0.003, 0.01, (0.67, 1.33)),
}


def load_prior(spec: str) -> Reality:
    """A prior by name (`PRIORS`: centred) or from a YAML file in the style of a reality;
    only model fields may differ from the exact cell. :raises RealityError: naming the
    field, or the unknown name."""
    if spec in PRIORS:
        return PRIORS[spec]
    if spec in PRESETS or (not Path(spec).suffix and not Path(spec).exists()):
        raise RealityError("param_prior", f"unknown prior {spec!r} (priors: "
                                          f"{', '.join(PRIORS)}; or a YAML file)")
    prior = load_reality(spec)
    exact = Reality()
    for name in NOT_MODEL:
        if getattr(prior, name) != getattr(exact, name):
            raise RealityError(name, f"is not part of the planner's model; a prior ({spec}) "
                                     "states only friction_scale, mass_scale, "
                                     "table_friction_scale, size_error_m and com_offset_m")
    return prior


class VariantRollouts:
    """Q-sample rollouts spread over model variants drawn from a prior.

    :param world: the nominal planning world (its scene and physics are drawn around).
    :param prior: what is known of the cell (`load_prior`).
    :param n: how many variants.
    :param rng: draws the variants (once, here).
    :param nthread: physics threads of each variant's pool.
    :param nominal: the planner's own pool: its `steps_simulated` counts the variants' too.
    """

    def __init__(self, world: World, prior: Reality, n: int, rng: np.random.Generator,
                 nthread: int | None, nominal: Rollouts) -> None:
        cells = [draw(prior, world.scene, world.physics, 0.0, rng) for _ in range(n)]
        self.draws = [cell.draws for cell in cells]  #: what each variant drew, for the record
        self.pools = [Rollouts(World(cell.scene, cell.physics, cell.com_offsets), nthread)
                      for cell in cells]
        self.nominal = nominal

    def close(self) -> None:
        """Stop every variant's threads."""
        for pool in self.pools:
            pool.close()

    def sequences(self, x0: np.ndarray, controls: np.ndarray, lengths: np.ndarray,
                  steps_per_action: int, settle_steps: int, b: float,
                  rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """`Rollouts.sequences` with row j in variant j mod n: boundaries (B, n+1, nstate)
        and settled (B, nstate) for controls (B, n, NU) from x0 (nstate,) or (B, nstate)."""
        controls = np.asarray(controls, dtype=float)
        lengths = np.asarray(lengths, dtype=int)
        rows_all = len(controls)
        x0 = np.broadcast_to(np.asarray(x0, dtype=float), (rows_all, x0.shape[-1]))
        boundaries = np.empty((rows_all, controls.shape[1] + 1, x0.shape[1]))
        settled = np.empty((rows_all, x0.shape[1]))
        for v, pool in enumerate(self.pools):
            rows = np.arange(v, rows_all, len(self.pools))
            if not rows.size:
                continue
            before = pool.steps_simulated
            boundaries[rows], settled[rows] = pool.sequences(
                x0[rows], controls[rows], lengths[rows], steps_per_action, settle_steps, b, rng)
            self.nominal.steps_simulated += pool.steps_simulated - before
        return boundaries, settled
