"""Issue 25: how heavy is the tail of each chosen push? One push-high TAMPC episode, and at
each decision (prepared, re-evaluated or re-planned: every call of TAMPC._choose) 600
more outcomes of the chosen first action, drawn on a random stream of their own (the
episode makes the decisions it makes without the probe; only its wall-clock times grow,
so a long episode may reach the time limit sooner). Prints, per decision, the target's
position (m), the action's speed (m/s) and heading (deg), its unsafe share over the
decision's own samples and over the 600, its drop share over the 600, the fallback's
scale if the fallback chose it, and the 1%, 50% and 99% quantiles of the target's
settled displacement (m). After a fallback decision, the drop share of its half, quarter
and tenth speed versions over 600 outcomes each.

Usage, from the repository root (tuning seeds only):
  .venv/bin/python results/risk/diagnosis/tail_probe.py SEED LEVEL [--set NAME=VALUE ...]
e.g. 22 high --set param_prior=results/risk/priors/centred.yaml
"""

from __future__ import annotations

import sys

import numpy as np

import tamp_planner.planners as planners
from tamp_planner.cli import main

PROBES = 600
_choose = planners.TAMPC._choose


def _outcomes(planner: planners.TAMPC, state: np.ndarray, action: np.ndarray,
              seed: int) -> np.ndarray:
    """PROBES settled states (PROBES, nstate) of `action` from `state`, own random stream."""
    saved, planner.rng = planner.rng, np.random.default_rng(seed)
    try:
        return planner._sample_first(state, action[None], PROBES)[1][0]
    finally:
        planner.rng = saved


def choose(self: planners.TAMPC, state: np.ndarray, opt) -> planners.Decision:
    """TAMPC._choose, then the probe of what it chose."""
    d = _choose(self, state, opt)
    world, off_table = self.world, -self.world.scene.safe_margin
    obj = world.object_positions(state)[world.target_index, :2]
    more = _outcomes(self, state, d.action, 777)
    moved = world.object_positions(more)[:, world.target_index, :2] - obj
    q = np.quantile(moved, [0.01, 0.5, 0.99], axis=0)
    heading = np.degrees(np.arctan2(d.action[1], d.action[0]))
    print(f"target ({obj[0]:+.3f}, {obj[1]:+.3f}) speed {np.linalg.norm(d.action[:2]):.3f} "
          f"heading {heading:.0f} unsafe {d.info['unsafe_share']:.2f} (own samples) "
          f"{float(self.unsafe_share(more)):.3f} (600) drop "
          f"{float(self.unsafe_share(more, off_table)):.3f} (600) fallback "
          f"{d.info.get('fallback_scale')} dx 1/50/99% {q[:, 0].round(3)} "
          f"dy {q[:, 1].round(3)}", flush=True)
    if d.info.get("fallback_scale") is not None:
        for scale in (0.5, 0.25, 0.1):
            slowed = d.action.copy()
            slowed[:3] *= scale
            drop = float(self.unsafe_share(_outcomes(self, state, slowed, 778), off_table))
            print(f"    x{scale} speed: drop {drop:.3f} (600)", flush=True)
    return d


if __name__ == "__main__":
    planners.TAMPC._choose = choose
    sys.exit(main(["episode", "--scenario", "push-high", "--seed", sys.argv[1], "--planner",
                   "tampc", "--uncertainty", sys.argv[2], *sys.argv[3:]]))
