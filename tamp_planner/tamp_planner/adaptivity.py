"""Task-adaptivity from a sweep's records: does a planner's speed follow the accuracy the
task demands at that moment, beyond the remaining distance?

"Fast first, slow later" is no proof: UAMPC's candidates run their path in n actions at
path length / (n dt) (Alg. 2), so its speed shrinks with the remaining distance too. Each
record holds, per action, on the observation it was decided on (`episode.action_geometry`):
the speed (m/s), the target's remaining distance d (m) and its margins to the table's edge
(m): along the push, m (the measure), and sideways of it, s; per episode the goal's size
(m). Per cell (scenario, level, planner) an OLS fit over its actions

    speed = a + b_margin * m + b_dist * d

gives the speed's change with the margin at the same remaining distance: a planner that
adapts to the task has b_margin > 0 (more room, faster), one whose speed follows d alone
has b_margin = 0. A push straight at the goal leaves the table at the far end beyond it,
so there m is d plus a constant (push-high: the 0.19 m from the goal circle to the
strip's end): within such a scenario m and d are nearly collinear (the table gives their
correlation r) and only the pushes that turn tell b_margin from b_dist. The sideways
margin s is not tied to d (on the strip: its half-width less the offset from the axis);
the same fit with s for m gives the sideways slope. Across the scenarios of a level
(`fits(..., pooled=True)`: push-high with push-low) m is no longer d plus one constant:
push-low's far edge lies 0.35 m beyond its goal circle against push-high's 0.19 m, so at
the same d its margins are larger, and the pooled b_margin is the speed's change with the
room the task leaves. Its goal is larger too, and with two scenarios the goal's size and
that offset cannot be told apart: the pooled slope is the task's accuracy as a whole, the
contrast the paper's claim is about. d enters linearly,
not clipped or logged: a candidate's speed is its path length (about d) over n dt, linear
in d for each n, and on push-high's demonstration (results/adaptivity/demo) log(d + 1 cm)
and d clipped at 0.2 m fitted about as well (R^2 0.10 and 0.09 against 0.09 for TAMPC,
0.04 and 0.03 against 0.03 for UAMPC). The goal's size is one value per scenario, so
within a cell it is in a; the table keeps it for fits across scenarios. The 95% interval
of each coefficient is a percentile bootstrap over episodes: whole episodes are
resampled, not actions, since the actions of an episode are correlated; RESAMPLES
resamples from the fixed seed SEED.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .records import Record

RESAMPLES = 2000  #: bootstrap resamples of a cell's episodes
SEED = 0  #: the bootstrap's rng seed (reproducible tables)
#: the per-action margin columns (m) of a record, by the name of their fit
MARGINS = {"along": "action_edge_margins_m", "side": "action_side_margins_m"}
#: the per-action fields every fit needs
FIELDS = ("action_goal_distances_m", "action_edge_margins_m")
Group = tuple[str, str, str]  #: (scenario, level, planner); pooled: "a+b" for the scenario
POOL_SEP = "+"  #: joins the scenarios of a pooled group's name


def recorded(record: Record) -> bool:
    """Whether a record holds the per-action geometry, one entry per action."""
    n = len(record.get("action_speeds", []))
    return all(len(record.get(f) or []) == n for f in FIELDS) and "goal_size_m" in record


@dataclass(frozen=True)
class Actions:
    """The per-action table: one entry per action with a direction (zero-velocity actions
    have no margin and are left out), each field (n,). scenario, level, planner: str;
    episode: the index of its record; speed (m/s); distance, margin (along the push), side
    (sideways; nan where not recorded) and goal_size: m."""

    scenario: np.ndarray
    level: np.ndarray
    planner: np.ndarray
    episode: np.ndarray
    speed: np.ndarray
    distance: np.ndarray
    margin: np.ndarray
    side: np.ndarray
    goal_size: np.ndarray

    def where(self, mask: np.ndarray) -> Actions:
        """The rows where mask (n,) is True."""
        return Actions(*(getattr(self, f)[mask] for f in self.__dataclass_fields__))

    def group(self, key: Group) -> Actions:
        """The rows of one (scenario, level, planner)."""
        s, lv, p = key
        return self.where((self.scenario == s) & (self.level == lv) & (self.planner == p))

    def groups(self) -> list[Group]:
        """The (scenario, level, planner) present, sorted."""
        return sorted(set(zip(self.scenario, self.level, self.planner, strict=True)))

    def pooled(self) -> dict[Group, Actions]:
        """Per (level, planner) with actions of two scenarios or more: the rows of all of
        them, under the key ("a+b" of the scenarios, sorted, level, planner)."""
        out = {}
        for level, planner in sorted(set(zip(self.level, self.planner, strict=True))):
            rows = self.where((self.level == level) & (self.planner == planner))
            names = sorted(set(rows.scenario))
            if len(names) > 1:
                out[(POOL_SEP.join(names), level, planner)] = rows
        return out


def action_table(records: Sequence[Record]) -> Actions:
    """The actions of the records that hold their geometry (`recorded`)."""
    rows = []
    for i, r in enumerate(records):
        if not recorded(r):
            continue
        sides = r.get("action_side_margins_m") or [None] * len(r["action_speeds"])
        for v, d, m, s in zip(r["action_speeds"], r["action_goal_distances_m"],
                              r["action_edge_margins_m"], sides, strict=True):
            if m is not None:
                rows.append((r["scenario"], r["level"], r["planner"], i, v, d, m,
                             np.nan if s is None else s, r["goal_size_m"]))
    cols = list(zip(*rows, strict=True)) if rows else [()] * 9
    kinds = [str] * 3 + [int] + [float] * 5
    return Actions(*(np.array(c, dtype=k) for c, k in zip(cols, kinds, strict=True)))


@dataclass(frozen=True)
class Fit:
    """speed = a + b_margin * margin + b_dist * distance over a cell's actions.

    coef: (3,) a (m/s), b_margin, b_dist ((m/s)/m); ci: (3, 2) their 95% bootstrap
    intervals; r: the correlation of margin and distance (near +-1: b_margin and b_dist
    cannot be told apart)."""

    n_actions: int
    n_episodes: int
    coef: np.ndarray
    ci: np.ndarray
    r: float


def _normal_equations(x: np.ndarray, y: np.ndarray, episode: np.ndarray
                      ) -> tuple[np.ndarray, np.ndarray]:
    """Per episode, X'X (E, k, k) and X'y (E, k) of rows x (n, k), y (n,)."""
    _, inverse = np.unique(episode, return_inverse=True)
    e = int(inverse.max()) + 1
    xtx, xty = np.zeros((e, x.shape[1], x.shape[1])), np.zeros((e, x.shape[1]))
    np.add.at(xtx, inverse, x[:, :, None] * x[:, None, :])
    np.add.at(xty, inverse, x * y[:, None])
    return xtx, xty


def fit(speed: np.ndarray, margin: np.ndarray, distance: np.ndarray, episode: np.ndarray,
        resamples: int = RESAMPLES, seed: int = SEED) -> Fit | None:
    """The OLS fit of speed (n,) on margin and distance (n,) (m), with the bootstrap over
    the episodes (n,) (ids); None with fewer than 2 episodes or a singular design."""
    x = np.column_stack([np.ones_like(speed), margin, distance])
    n_episodes = len(np.unique(episode))
    if n_episodes < 2 or np.linalg.matrix_rank(x) < x.shape[1]:
        return None
    xtx, xty = _normal_equations(x, speed, episode)
    coef = np.linalg.solve(xtx.sum(axis=0), xty.sum(axis=0))
    rng = np.random.default_rng(seed)
    counts = rng.multinomial(n_episodes, np.full(n_episodes, 1 / n_episodes), size=resamples)
    a, c = np.einsum("be,eij->bij", counts, xtx), np.einsum("be,ei->bi", counts, xty)
    boot = np.einsum("bij,bj->bi", np.linalg.pinv(a), c)  # pinv: a resample may be singular
    ci = np.percentile(boot, [2.5, 97.5], axis=0).T
    r = float(np.corrcoef(margin, distance)[0, 1])
    return Fit(len(speed), n_episodes, coef, ci, r)


def fits(table: Actions, margin: str = "along", pooled: bool = False
         ) -> dict[Group, Fit | None]:
    """Per (scenario, level, planner) the `fit` on margin "along" the push or "side"; with
    pooled, per (level, planner) over its scenarios together (`Actions.pooled`)."""
    cells = table.pooled() if pooled else {k: table.group(k) for k in table.groups()}
    out = {}
    for key, g in cells.items():
        m = g.margin if margin == "along" else g.side
        ok = ~np.isnan(m)
        out[key] = fit(g.speed[ok], m[ok], g.distance[ok], g.episode[ok])
    return out


def _bins(distance: np.ndarray, k: int) -> np.ndarray:
    """k + 1 edges (m) splitting distance (n,) into k bins of about equal counts."""
    edges = np.quantile(distance, np.linspace(0, 1, k + 1))
    edges[-1] += 1e-9
    return edges


def plot(records: Sequence[Record], out: Path, bins: int = 3) -> Path | None:
    """adaptivity.png in out: speed against margin (along the push, then sideways), one row
    per scenario and level and margin, one column per bin of remaining distance, a scatter
    and the fitted line (at the bin's median distance) per planner. None if no record holds
    the geometry."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    table = action_table(records)
    if not len(table.speed):
        return None
    cells = sorted({(s, lv) for s, lv, _ in table.groups()})
    rows = [(s, lv, kind) for s, lv in cells for kind in MARGINS]
    planners = sorted(set(table.planner))
    fitted = {kind: fits(table, kind) for kind in MARGINS}
    fig, axes = plt.subplots(len(rows), bins, figsize=(4.2 * bins, 3.2 * len(rows)),
                             squeeze=False)
    for ax_row, (scenario, level, kind) in zip(axes, rows, strict=True):
        here = table.where((table.scenario == scenario) & (table.level == level))
        edges = _bins(here.distance, bins)
        for j, ax in enumerate(ax_row):
            for i, planner in enumerate(planners):
                _panel(ax, here, (scenario, level, planner), kind, edges[j:j + 2],
                       fitted[kind].get((scenario, level, planner)), f"C{i}")
            ax.set_title(f"{scenario} {level}: d {100 * edges[j]:.0f}-{100 * edges[j + 1]:.0f} cm",
                         fontsize=9)
            ax.set_xlabel(f"margin {'along the push' if kind == 'along' else 'sideways'} (m)")
            ax.set_ylabel("speed (m/s)")
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
    fig.tight_layout()
    path = Path(out) / "adaptivity.png"
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def _panel(ax, table: Actions, key: Group, kind: str, edges: np.ndarray, f: Fit | None,
           color: str) -> None:
    """One planner's actions with remaining distance in [edges[0], edges[1]) and its line."""
    g = table.group(key)
    m = g.margin if kind == "along" else g.side
    inside = (g.distance >= edges[0]) & (g.distance < edges[1]) & ~np.isnan(m)
    label = key[2].upper()
    ax.scatter(m[inside], g.speed[inside], s=10, alpha=0.5, color=color, label=label)
    if f is not None and inside.any():
        xs = np.linspace(m[inside].min(), m[inside].max(), 2)
        d = float(np.median(g.distance[inside]))
        ax.plot(xs, f.coef[0] + f.coef[1] * xs + f.coef[2] * d, color=color)


__all__ = ["Actions", "Fit", "MARGINS", "POOL_SEP", "action_table", "fit", "fits", "plot",
           "recorded"]
