"""Every tunable value of the planner, each with a named default and a note.

"paper" means the value comes from Agboh & Dogar, "Pushing Fast and Slow";
"chosen" means the paper leaves it open and we picked it, with the reason.
Units: metres, seconds, radians, kilograms.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

#: Uncertainty levels of Sec. 8.1: the slope b of the variance function beta(u) = b*||u||. (paper)
UNCERTAINTY_LEVELS: dict[str, float] = {"none": 0.0, "low": 0.05, "medium": 0.075, "high": 0.1}

#: Episode time limit: planning plus execution, Sec. 8.1 "timeout of 3 minutes". (paper)
TIME_LIMIT_S = 180.0


def calibrated_b(path: str) -> float:
    """The slope b in a file written by `tamp calibrate --out` (JSON with a key `b`).
    Raises ValueError naming the file and the problem."""
    import json

    try:
        with open(path, encoding="utf-8") as f:
            b = json.load(f)["b"]
    except OSError as exc:
        raise ValueError(f"uncertainty file {path}: cannot read: {exc.strerror or exc}") from None
    except (ValueError, KeyError, TypeError):
        raise ValueError(f"uncertainty file {path}: not a `tamp calibrate` result "
                         "(JSON with a number `b`)") from None
    if isinstance(b, bool) or not isinstance(b, (int, float)) or not math.isfinite(b) or b < 0:
        raise ValueError(f"uncertainty file {path}: b must be a finite number >= 0, got {b!r}")
    return float(b)


def parse_uncertainty(level: str | float) -> float:
    """Turn a level name (none/low/medium/high), a number, or the JSON file `tamp calibrate
    --out` writes, into the slope b >= 0.

    Raises ValueError naming the accepted values for anything else.
    """
    if isinstance(level, (int, float)) and not isinstance(level, bool):
        b = float(level)
    elif isinstance(level, str) and level.strip().lower() in UNCERTAINTY_LEVELS:
        return UNCERTAINTY_LEVELS[level.strip().lower()]
    else:
        try:
            b = float(level)
        except (TypeError, ValueError):
            if isinstance(level, str) and level.endswith(".json"):
                return calibrated_b(level)
            names = ", ".join(UNCERTAINTY_LEVELS)
            raise ValueError(
                f"uncertainty must be one of {names}, a number >= 0 or a file written by "
                f"`tamp calibrate`, got {level!r}"
            ) from None
    if not math.isfinite(b) or b < 0.0:
        raise ValueError(f"uncertainty b must be a finite number >= 0, got {level!r}")
    return b


@dataclass(frozen=True)
class PhysicsConfig:
    """MuJoCo settings shared by the planning and the execution world."""

    #: Physics step h (s). chosen: the largest step whose planning error against a 1 ms
    #: reference stays bounded (tests/core/test_physics_accuracy.py); speed is mostly physics.
    timestep: float = 0.005
    #: tau, the period over which the variance b*||u|| of Eq. 11 accrues (s): a physics step
    #: h gets variance b*||u||*h/tau, so the spread does not depend on h. chosen (the paper
    #: gives no step): docs/results.md ("How the chosen constants were chosen")
    noise_period: float = 0.05
    #: r in ||u|| = ||(vx, vy, r*yaw_rate, finger_rate)||: the yaw rate enters the noise as the
    #: speed of the fingertips (m). chosen: docs/results.md ("How the chosen constants ...")
    noise_yaw_radius: float = 0.075
    #: Objects get the noise only while the gripper's centre is within this distance (m) of
    #: them (plus their footprint radius); None = every object at every step, as Eq. 11 reads.
    #: chosen: None for push, 0.15 for clutter: docs/results.md ("How the chosen constants ...")
    noise_reach: float | None = None
    #: Constraint solver iterations. chosen: contacts here are few and simple.
    solver_iterations: int = 30
    #: Gain of the gripper's velocity actuators (N*s/m, N*m*s/rad). chosen: tracks the
    #: commanded velocity within a few ms against the heaviest object (0.8 kg).
    gripper_kv: float = 800.0
    #: Friction of the table surface; MuJoCo takes the larger of two touching geoms, so a
    #: low table value lets each object's own coefficient (0.2-0.6) govern. chosen.
    table_friction: float = 0.1
    #: Friction of the gripper's palm and fingers. chosen: rubber-padded fingers.
    gripper_friction: float = 0.8


@dataclass(frozen=True)
class CostWeights:
    """Weights of Eq. 4 and the terminal costs of Sec. 6."""

    #: w_e, edge cost weight. chosen: one sample outside the safe zone must outweigh several
    #: extra actions (k_act), so that risky fast pushes lose on narrow tables.
    w_edge: float = 100.0
    #: k in w_e*exp(k*d_P) (1/m). chosen: cost grows e-fold every 2.5 cm past the safe zone.
    k_edge: float = 40.0
    #: w_s, environment disturbance weight (1/m^2). chosen: small; motion of other objects.
    w_disturb: float = 1.0
    #: k_act, constant cost per action. chosen: the unit against which time is traded.
    k_act: float = 1.0
    #: w_f, terminal cost weight (1/m^2). chosen: 3 cm outside the goal costs about one action.
    w_final: float = 1000.0
    #: w_phi, weight of the gripper-to-target angle in the grasp terminal cost (m^2/rad^2).
    w_phi: float = 0.05


@dataclass(frozen=True)
class PlannerConfig:
    """Settings of Alg. 1-4 and the baselines of Sec. 7."""

    #: Delta_t, duration of one action (s). chosen: a single 0.5 s push covers a low-accuracy
    #: table in one action (Fig. 1) at speeds a UR5 reaches.
    dt: float = 0.5
    #: t_rest, settling time after each action before the state is judged (s). chosen: the
    #: slowest object (friction 0.2) stops within 0.35 s after a 0.8 m/s push.
    t_rest: float = 0.4
    #: Also settle for t_rest before the optimizer's terminal cost. chosen: a fast push's object
    #: keeps sliding after the gripper stops; judging it in flight misleads the optimizer.
    settle_before_terminal: bool = True
    #: n_min, n_max: fewest and most actions in a candidate (Alg. 2). chosen: 1 allows the
    #: single fast push of Fig. 1; 10 gives speeds down to ~0.06 m/s over 0.3 m.
    n_min: int = 1
    n_max: int = 10
    #: N, number of candidate sequences (Alg. 1). chosen: fast, medium and slow speeds.
    n_candidates: int = 5
    #: K, noisy rollouts per optimizer iteration (Alg. 3). paper: "e.g. K=8".
    k_samples: int = 8
    #: Q, stochastic samples per candidate first action (Alg. 1). chosen: with Q = 10 a fast
    #: push that throws the object off 1 time in 10 often went unseen; on push-high seeds 0-9
    #: TAMPC succeeded 10/10 (medium) and 9/10 (high) with Q = 20, against 8/10 and 8/10.
    q_samples: int = 20
    #: Successive halving over the Q samples (`TAMPC.evaluate_first_actions`): Q/4 each,
    #: then the better half twice as many, until the survivors have Q (60 of 100 outcomes
    #: for N = 5, Q = 20). tuned on seeds 0-19 at medium, with the lookahead: push-high 20/20
    #: with and without, push-low 20/20 with and without.
    q_halving: bool = True
    #: Chance constraint (beyond the paper, `TAMPC.screen`): a candidate whose share of
    #: sampled next states with an object outside the safe zone exceeds this may not be
    #: chosen (where none qualifies, the least risky may). 1.0: off, the paper's rule.
    #: chosen with risk_confirm_samples on push-high tuning seeds 0-149 at medium
    #: (docs/planner.md, "Why TAMPC dropped the object"): 3 drops with the paper's rule,
    #: 4 with the constraint alone, 1 with its confirmation samples.
    risk_unsafe_share: float = 0.0
    #: More samples where the risk is: the candidate about to be chosen is first sampled
    #: this many more times per m/s of its first action's speed (rounded up), and the
    #: chance constraint judged over all its samples; one that fails gives way to the next
    #: best. The outcomes' tail is heavy and grows with speed (a 0.5 m/s push leaves the
    #: safe zone 1 time in 6, a 0.1 m/s push almost never), so Q = 20 often misses it.
    #: 0: no confirmation. chosen: 400 (80 more at 0.2 m/s, 200 at 0.5 m/s).
    risk_confirm_samples: float = 400.0
    #: Confirmation samples only where the risk is: a candidate none of whose Q samples
    #: comes within this distance (m) of the edge it is judged against (the safe zone's,
    #: or the table's in the fallback) is judged on its Q samples alone. On a wide table
    #: most pushes end far from every edge, and their confirmation samples were most of the
    #: planning work. 0: every candidate is confirmed (as before). Not adopted: 0.1 halved
    #: push-low's steps per decision but dropped one object and stalled another in 200
    #: evaluation episodes at low, where confirming all keeps every one (docs/planner.md).
    risk_confirm_near_m: float = 0.0
    #: The chance constraint counts a sample as unsafe this far (m) inside the safe zone
    #: already (an object at the margin has no safe push left on a narrow table). 0: off.
    #: Not adopted: 0.01 kept 199 of 200 push-high tuning episodes at high against 197,
    #: but dropped 5 of 600 evaluation episodes at low to high, as 0 does
    #: (docs/planner.md, "A buffer inside the safe zone").
    risk_buffer_m: float = 0.0
    #: Where no candidate meets the chance constraint: the constraint on dropping the
    #: object instead (off the table or fallen), over the candidates' first actions and
    #: their versions at half and a quarter of the speed, the fastest first
    #: (`TAMPC.fallback`). False: the least risky candidate by the safe zone, which from
    #: the margin was a fast push that threw the object. chosen on push-high tuning seeds
    #: 0-199 at high (docs/planner.md): 4 drops without, 2 with.
    risk_fallback: bool = True
    #: The fallback judges each option's drops over at least this many samples (its Q and
    #: confirmation samples, more drawn where those are fewer). From the margin a push that
    #: drops the object 1-2 times in 100 passed its 20 + 400/m/s samples unseen while a
    #: slower one that never drops was next in line. 0: the confirmation samples only.
    #: Not adopted: 200 (with risk_recovery=2) kept 13 of the 14 tuning episodes that reach
    #: the fallback against 11, but 6 of 10 such evaluation episodes against 8, at 3x the
    #: planning work (docs/planner.md, "More samples in the fallback").
    risk_fallback_samples: int = 0
    #: The order in which the fallback tries its options: "speed", the fastest first and
    #: by value within a speed (slow down only as far as keeping the object needs);
    #: "value", by value alone (the running cost over the option's samples plus the rest of
    #: its candidate's sequence, whose edge cost grows with the depth in the margin: the
    #: option whose whole plan brings the object back inward best). "speed": "value" kept
    #: 12 of the 14 tuning episodes that reach the fallback, against 11 (docs/planner.md).
    risk_fallback_order: str = "speed"
    #: Where the target is in the margin: this many more candidates that push it back
    #: into the safe zone first (at 45 degrees to the centre line of its table rectangle,
    #: then to the goal: `Task.recovery_path`), of n_min to n_max actions like the others.
    #: The straight pushes to the goal barely point inward from there. 0: none (the
    #: paper's candidates only). Not tuned yet: 0.
    risk_recovery: int = 0
    #: Parameter uncertainty in the samples (beyond the paper, `tamp_planner.prior`): a
    #: prior over the cell's model, by name (`prior.PRIORS`) or a YAML file in the style of
    #: a reality (friction_scale, mass_scale, table_friction_scale, size_error_m,
    #: com_offset_m), from which the planner draws param_variants model variants at its
    #: start; its Q samples (and confirmation samples) go round them. "none" (or ""): the
    #: nominal model only (the paper's). chosen: "centred" (friction and mass within a third either
    #: way) gained on every cell of the evaluation and lost on none: push-high drops 5
    #: against 7 of 600, push-low 0 against 1 of 800, `lab` 98% against 94%, the worn cell
    #: 92% against 82% (those two against the planner before its fallback); at 0.3-0.5 s
    #: more per episode (docs/planner.md).
    param_prior: str = "centred"
    param_variants: int = 4
    #: I_max, optimizer iterations (Alg. 3). chosen: enough to fix the straight line's aim.
    i_max: int = 6
    #: C_thresh: stop optimizing once the avoidable cost (total minus n*k_act) is below this.
    #: chosen: the constant k_act per action cannot be optimized away, so it is left out.
    c_thresh: float = 0.05
    #: Greedy update (Eq. 8) or MPPI-weighted (Eq. 9). paper: greedy for K=8.
    update: str = "greedy"
    #: lambda of Eq. 9. chosen: of the order of one action's cost.
    mppi_lambda: float = 1.0
    #: Sampling std of the linear velocity variation, relative to the candidate's speed, and
    #: its floor (m/s). chosen: explores aim and speed in proportion to the push.
    nu_linear_rel: float = 0.25
    nu_linear_min: float = 0.01
    #: Sampling std of the yaw-rate variation (rad/s). chosen.
    nu_yaw: float = 0.2
    #: Sampling std of the finger velocity variation (m/s). chosen: 0. The candidates open
    #: the hand and the episode closes it for the grasp; the approach cost does not depend on
    #: the fingers, so sampling them (0.02 m/s was tried) only let them drift shut.
    nu_finger: float = 0.0
    #: MPC's quasi-static pushing speed (m/s) (Sec. 7). chosen on tuning seeds 0-39: the
    #: fastest of 0.02, 0.03, 0.045 and 0.06 that kept success (push-high at b = 0, medium,
    #: high: 40/40, 39/40, 39/40 at 0.06 against 40/40 each at 0.03, in 12.5 s instead of
    #: 27 s; push-low medium 40/40 both). 0.06 is also where quasi-static ends: an object
    #: of the lowest friction (mu 0.2) slides v^2 / (2 mu g) = 0.9 mm after the pusher
    #: stops.
    mpc_speed: float = 0.06
    #: MPC's horizon in actions. 0 (the default): derived at every decision, enough actions
    #: to cover the task's path from where it stands at mpc_speed (path length / (mpc_speed
    #: x dt)), as the paper's MPC plans to the goal. n >= 1: at most n (a fixed count of 10,
    #: 0.15 m, fell short of the 0.30-0.37 m pushes, and its terminal cost then drove the
    #: optimizer to speed up).
    mpc_horizon: int = 0
    #: MPC's speed ceiling (m/s): its optimizer never pushes faster, as the paper's MPC
    #: uses only slow actions (Sec. 1, 7); an object of mu 0.2 slides 2.6 mm after a push
    #: at 0.1 m/s. 0: no ceiling beyond max_linear_speed. chosen with mpc_speed (5/3 of
    #: it); at 0.03 m/s a ceiling of 0.05 changed no outcome on push-high tuning seeds 0-39
    #: (40/40 with or without at b = 0 and medium), and without one actions reached 0.084.
    mpc_max_speed: float = 0.1
    #: Beside the warm start, MPC also optimizes a fresh quasi-static sequence and keeps
    #: the cheaper. chosen on push-high tuning seeds 0-39 at b = 0: the warm start alone
    #: succeeded 35/40 at 0.03 m/s and 37/40 at 0.06 (runs crept for 200 actions a few mm
    #: short of the goal, their cost below c_thresh, or dropped); with the fresh sequence,
    #: 40/40 at both.
    mpc_fresh: bool = True
    #: Command limits of the planar gripper (m/s, rad/s, m/s). chosen: UR5 tool speeds.
    max_linear_speed: float = 1.0
    max_yaw_rate: float = 1.5
    max_finger_speed: float = 0.1
    #: Physics threads for batched rollouts; None = every core. chosen.
    nthread: int | None = None
    #: Decide during the previous action (`tamp_planner.lookahead`): prepare decision k+1
    #: from the resting state the planning world predicts for action k, then keep it when
    #: the observation is within lookahead_keep_m (m) of the prediction, re-evaluate its
    #: candidates within lookahead_replan_m, and re-plan beyond. False: every decision from
    #: scratch once the objects rest. tuned on TAMPC at medium, push-high seeds 0-19 and
    #: push-changing seeds 0-9: re-planning beyond 1, 2 and 5 cm and never gave 20/20 and
    #: 9/10, 19/20 and 10/10, 20/20 and 10/10, 20/20 (push-high only); 5 cm re-plans 9% of the
    #: decisions (1 cm: 66%). A prediction error below 2 mm is rare at medium (3 in 100).
    lookahead: bool = True
    lookahead_keep_m: float = 0.002
    lookahead_replan_m: float = 0.05
    #: A re-evaluation judges only the prepared candidates of the K least values again (0:
    #: all), and all of them where none of those K meets the chance constraint (the
    #: fallback then has every candidate). The repair's Q samples are proportional to K.
    #: tuned: 3 on push-high tuning seeds 0-29 (a re-evaluation 19-34% shorter, success as
    #: before on evaluation seeds, docs/planner.md); with lookahead_at_rest, on tuning seeds
    #: 0-19/0-9, 74% of push-high's repairs and 26% of clutter's fit in t_rest (0: 22%, 3%)
    #: with every episode kept (`results/lookahead/rest/tune`).
    lookahead_reevaluate_top: int = 3
    #: Prepare for the distribution, not for one point (issue 26): beside the decision
    #: from the predicted resting state, decisions from K - 1 representative outcomes of
    #: the chosen action's Q samples (`lookahead.representatives`: greedy k-medoids under
    #: the prediction error), and the nearest of them repaired once the objects rest.
    #: Over ROS a further decision is prepared only where one as long as the last fits
    #: before the action is expected to end (as long as the last one took); in-process
    #: all K are, and what outlasts the action is waited for. 1: the predicted state only
    #: (as before). Measured and left off: 1. K = 4 halved the prediction error (16 to
    #: 9 mm) but its decisions outlast the action on 2 cores (docs/planner.md).
    lookahead_prepare: int = 1
    #: Repair at rest (issue 26): observe the objects as soon as they all rest after the
    #: push, within t_rest, and repair the prepared decision from that observation during
    #: what is left of t_rest, not once t_rest is over. Where they move again before t_rest
    #: ends (over ROS), the repair is made again from the last observation. False: the
    #: observation at t_rest's end, as before. chosen: in-process the objects rest a median
    #: 0.04-0.07 s after the push's end (90th percentile 0.11-0.21 s), so about 0.3 s of
    #: each t_rest is free for the repair. On tuning seeds (TAMPC at medium, 0-19 push-high,
    #: 0-9 push-changing and clutter, `results/lookahead/rest/tune`) it kept every object as
    #: before, and the robot waited 21% of push-high's time instead of 34%, 56% of
    #: push-changing's instead of 61% (1 thread per episode, on the work clock).
    lookahead_at_rest: bool = True
    #: Over ROS, begin the first decision from the scene as its file gives it while the
    #: episode starts (the recorder's match, the first poses), and repair it for the first
    #: observation like a prepared one (`Lookahead.anticipate`). In-process nothing
    #: starts before the first observation, so it does nothing there. chosen: the robot
    #: waits for the first decision in full without it (0.3-1.8 s; docs/planner.md).
    lookahead_first_from_scene: bool = True
    #: Plan in a process of its own (`tamp_planner.remote`, issue 26): the planner's
    #: Python work then holds no lock of the node's, so over ROS the next decision is
    #: prepared from the start of the action, beside the command stream, rather than once
    #: its command has been streamed. The decisions are the same. Off here, on in the
    #: planner node (`ros.planner_params.NODE_SETTINGS`): with the repair at rest, `make
    #: demo`'s total was 1.45x its execution with it against 2.25x without (docs/planner.md).
    planner_process: bool = False
    weights: CostWeights = field(default_factory=CostWeights)
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)

    def __post_init__(self) -> None:
        checks = {
            "dt": self.dt > 0,
            "t_rest": self.t_rest >= 0,
            "n_min": self.n_min >= 1,
            "n_max": self.n_max >= self.n_min,
            "n_candidates": self.n_candidates >= 1,
            "k_samples": self.k_samples >= 1,
            "q_samples": self.q_samples >= 1,
            "risk_unsafe_share": 0.0 <= self.risk_unsafe_share <= 1.0,
            "risk_confirm_samples": self.risk_confirm_samples >= 0,
            "risk_confirm_near_m": self.risk_confirm_near_m >= 0,
            "risk_buffer_m": self.risk_buffer_m >= 0,
            "param_variants": self.param_variants >= 1,
            "risk_recovery": self.risk_recovery >= 0,
            "risk_fallback_samples": self.risk_fallback_samples >= 0,
            "i_max": self.i_max >= 0,
            "update": self.update in ("greedy", "mppi"),
            "risk_fallback_order": self.risk_fallback_order in ("speed", "value"),
            "param_prior": isinstance(self.param_prior, str),
            "mppi_lambda": self.mppi_lambda > 0,
            "mpc_speed": self.mpc_speed > 0,
            "mpc_horizon": self.mpc_horizon >= 0,
            "mpc_max_speed": self.mpc_max_speed >= 0,
            "max_linear_speed": self.max_linear_speed > 0,
            "lookahead_keep_m": self.lookahead_keep_m >= 0,
            "lookahead_replan_m": self.lookahead_replan_m >= self.lookahead_keep_m,
            "lookahead_prepare": self.lookahead_prepare >= 1,
            "lookahead_reevaluate_top": self.lookahead_reevaluate_top >= 0,
            "physics.noise_reach": self.physics.noise_reach is None or self.physics.noise_reach > 0,
            "physics.timestep": self.physics.timestep > 0,
            "physics.noise_period": self.physics.noise_period > 0,
            "physics.solver_iterations": self.physics.solver_iterations >= 1,
        }
        bad = [name for name, ok in checks.items() if not ok]
        if bad:
            value = getattr(self.physics if "." in bad[0] else self, bad[0].split(".")[-1])
            raise ValueError(f"invalid planner setting {bad[0]}={value!r}")
        steps = self.dt / self.physics.timestep
        if abs(steps - round(steps)) > 1e-9 or round(steps) < 1:
            raise ValueError(
                f"dt={self.dt} must be a whole multiple of the physics timestep "
                f"{self.physics.timestep}"
            )

    @property
    def prior(self) -> str | None:
        """param_prior, or None where it names no prior ("none" or "": the paper's model)."""
        return None if self.param_prior in ("", "none") else self.param_prior

    @property
    def steps_per_action(self) -> int:
        """Physics steps in one action of length dt."""
        return round(self.dt / self.physics.timestep)

    @property
    def settle_steps(self) -> int:
        """Physics steps in the t_rest settling phase."""
        return round(self.t_rest / self.physics.timestep)

    def replace(self, **changes: object) -> PlannerConfig:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


def flat_settings(cfg: PlannerConfig) -> dict[str, object]:
    """Every setting of cfg by its flat name (`dt`, `weights.w_edge`, `physics.timestep`)."""
    out: dict[str, object] = {}
    for prefix, obj in (("", cfg), ("weights.", cfg.weights), ("physics.", cfg.physics)):
        for f in dataclasses.fields(obj):
            if f.name not in ("weights", "physics"):
                out[prefix + f.name] = getattr(obj, f.name)
    return out


def config_from_overrides(overrides: dict[str, object]) -> PlannerConfig:
    """Build a PlannerConfig from flat `name=value` overrides, rejecting unknown names.

    Weight and physics fields are addressed as `weights.w_edge`, `physics.timestep`.
    """
    top, weights, physics = {}, {}, {}
    fields_of = {
        "": {f.name for f in dataclasses.fields(PlannerConfig)} - {"weights", "physics"},
        "weights": {f.name for f in dataclasses.fields(CostWeights)},
        "physics": {f.name for f in dataclasses.fields(PhysicsConfig)},
    }
    for key, value in overrides.items():
        group, _, name = key.rpartition(".")
        if group not in fields_of or name not in fields_of[group]:
            raise ValueError(f"unknown planner setting {key!r}")
        {"": top, "weights": weights, "physics": physics}[group][name] = value
    return PlannerConfig(weights=CostWeights(**weights), physics=PhysicsConfig(**physics), **top)
