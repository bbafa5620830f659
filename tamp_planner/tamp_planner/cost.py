"""Running cost (Eq. 4) and terminal costs (Sec. 6), vectorized over batches of rollouts.

Every cost returns a `Costs`: the per-action totals C[t] that Alg. 3-4 sum, and the named
terms they are made of (edge, disturbance, action, terminal), which add up to the total.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import CostWeights
from .world import World

#: Cap on d_P (m) inside the exponential, so a dropped object's cost stays finite. chosen:
#: exp(40 * 0.25) = 2.2e4 already dwarfs every other term.
MAX_EDGE_DISTANCE = 0.25


@dataclass
class Costs:
    """Costs of B rollouts of up to n actions.

    per_action: (B, n) C[t], the terminal cost included in each row's last action;
    terms: name -> (B, n) array, summing to per_action.
    """

    per_action: np.ndarray
    terms: dict[str, np.ndarray]

    @property
    def total(self) -> np.ndarray:
        """(B,) Sum(C) of each rollout."""
        return self.per_action.sum(axis=1)

    def term_totals(self) -> dict[str, np.ndarray]:
        """name -> (B,) each term summed over the actions."""
        return {k: v.sum(axis=1) for k, v in self.terms.items()}


def edge_distance(world: World, positions: np.ndarray, buffer: float = 0.0) -> np.ndarray:
    """d_P (m) of Fig. 4 for object positions (..., D, 3): how far each object's centre is
    outside the safe zone (shrunk by `buffer` m), plus how far it has fallen below its
    resting height; 0 inside."""
    scene = world.scene
    planar = scene.table.distance_outside(positions[..., :2], scene.safe_margin + buffer)
    fallen = np.maximum(world.rest_z - positions[..., 2] - 0.005, 0.0)
    return planar + fallen


def edge_cost(world: World, positions: np.ndarray, w: CostWeights) -> np.ndarray:
    """w_e * exp(k * d_P) summed over objects, 0 for objects inside the safe zone. (...,)."""
    d = edge_distance(world, positions)
    cost = np.where(d > 0, w.w_edge * np.exp(w.k_edge * np.minimum(d, MAX_EDGE_DISTANCE)), 0.0)
    return cost.sum(axis=-1)


def trajectory_costs(world: World, boundaries: np.ndarray, lengths: np.ndarray,
                     w: CostWeights, terminal_states: np.ndarray | None = None,
                     with_terminal: bool = True) -> Costs:
    """Costs of rollouts given their action-boundary states (Alg. 4).

    boundaries: (B, n+1, nstate) x_0..x_n; lengths: (B,) actions per row (rows shorter
    than n have their padding masked out); terminal_states: (B, nstate) where L_f is
    judged (default: x at each row's last action end). with_terminal=False gives the
    running cost only (Alg. 1 line 8). Where terminal_states are given they also stand in
    for x_n in the last action's running cost, so an object still sliding at the end of a
    push is judged where it comes to rest.
    """
    lengths = np.asarray(lengths, dtype=int)
    batch, n1, _ = boundaries.shape
    if terminal_states is not None:
        boundaries = boundaries.copy()
        boundaries[np.arange(batch), lengths] = terminal_states
    n = n1 - 1
    valid = np.arange(n)[None, :] < lengths[:, None]
    pos = world.object_positions(boundaries)  # (B, n+1, D, 3)
    edge = edge_cost(world, pos[:, 1:], w)
    step = pos[:, 1:, :, :2] - pos[:, :-1, :, :2]
    disturb = w.w_disturb * (step**2).sum(axis=-1).sum(axis=-1)
    action = np.full((batch, n), w.k_act)
    terms = {"edge": edge, "disturbance": disturb, "action": action}
    terms = {k: np.where(valid, v, 0.0) for k, v in terms.items()}
    term = np.zeros((batch, n))
    if with_terminal:
        final = boundaries[np.arange(batch), lengths]
        last = np.clip(lengths - 1, 0, n - 1)
        term[np.arange(batch), last] = w.w_final * world.task.terminal(world, final, w)
    terms["terminal"] = term
    per_action = sum(terms.values())
    per_action = np.where(np.isfinite(per_action), per_action, np.inf)
    return Costs(per_action=per_action, terms=terms)
