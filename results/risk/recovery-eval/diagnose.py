"""Issue 25: one push-high episode at high with the centred prior and 2 recovery
candidates, printing each decision: the target's position (m), how many candidates and
whether a recovery path exists there (the last risk_recovery candidates are then the
recovery ones), the chosen candidate, its speed (m/s), unsafe share and fallback scale,
and every candidate's value, unsafe share over its samples and first-action speed.

Usage, from the repository root: .venv/bin/python results/risk/recovery-eval/diagnose.py SEED
"""

from __future__ import annotations

import sys

import numpy as np

import tamp_planner.planners as planners
from tamp_planner.cli import main

_choose = planners.TAMPC._choose


def choose(self: planners.TAMPC, state: np.ndarray, opt) -> planners.Decision:
    """TAMPC._choose, printing what it chose from."""
    d = _choose(self, state, opt)
    recovery = self.task.recovery_path(self.world, state) is not None
    obj = self.world.object_positions(state)[self.world.target_index, :2]
    speeds = np.linalg.norm(opt.controls[:, 0, :2], axis=1)
    print(f"obj ({obj[0]:+.3f}, {obj[1]:+.3f}) n={len(opt.controls)} recovery={recovery} "
          f"chosen={d.chosen} speed={np.linalg.norm(d.action[:2]):.3f} "
          f"share={d.info['unsafe_share']:.2f} fallback={d.info.get('fallback_scale')}"
          f" | values {' '.join(f'{v:.0f}' for v in d.values)}"
          f" | shares {' '.join(f'{s:.2f}' for s in self.unsafe_share(d.samples))}"
          f" | speeds {' '.join(f'{s:.2f}' for s in speeds)}", flush=True)
    return d


if __name__ == "__main__":
    planners.TAMPC._choose = choose
    sys.exit(main(["episode", "--scenario", "push-high", "--seed", sys.argv[1], "--planner",
                   "tampc", "--uncertainty", "high", "--set",
                   "param_prior=results/risk/priors/centred.yaml", "--set", "risk_recovery=2"]))
