# tamp-planner-node (node tamp_planner): its parameters, as a ROS 2 parameter file. Generated
#   from tamp_planner.ros.planner_params.PlannerNodeParams by `python -m
#   tamp_planner.ros.params_example`: change the scheme and rerun it, not this file.
#
# Use: tamp-planner-node --ros-args --params-file planner_node.params.yaml [-p NAME:=VALUE ...],
#   or tamp-bringup --params-file FILE (one file may hold the sections of several nodes, and /**
#   for all; bringup's own flags win over it).
#
# Each parameter is set to its default, a REQUIRED one to an example value. Values are typed as
#   rcl types them: 1.0 is a number, "1.0" text; a number parameter takes an integer too.
#
# The planner settings of tamp_planner.config, by flat name, are commented out: unset, each
#   takes the scene task's default (said where a task has its own), or this node's own where it
#   has one; uncomment one to set it.
tamp_planner:
  ros__parameters:

    # REQUIRED (no default; the value here is an example): the scene YAML; its objects are the
    #   bodies
    scene_file: scene.yaml

    # the planner: tampc, uampc, mpc (TAMPC is Alg. 1; the others are the baselines of Sec. 7)
    #   (default tampc)
    planner: tampc

    # b of the planner's evaluation: a level name (none, low, medium, high), a number or a `tamp
    #   calibrate` file (default medium)
    uncertainty: medium

    # the episode's seed (its planner stream) (default 0)
    seed: 0

    # planning plus execution (s) (default 180.0)
    time_limit_s: 180.0

    # rate of /tamp/cmd_vel (Hz) (default 50.0)
    command_rate_hz: 50.0

    # node name of a recorder whose subscriptions must match the planner's publishers before it
    #   acts ('': none) (default "")
    await_recorder: ""

    # how long to wait for it (s) (default 15.0)
    await_recorder_s: 15.0

    # --- planner settings (tamp_planner.config), commented out ---

    # Delta_t, duration of one action (s). chosen: a single 0.5 s push covers a low-accuracy
    #   table in one action (Fig. 1) at speeds a UR5 reaches. (default 0.5)
    # dt: 0.5

    # t_rest, settling time after each action before the state is judged (s). chosen: the
    #   slowest object (friction 0.2) stops within 0.35 s after a 0.8 m/s push. (default 0.4)
    # t_rest: 0.4

    # Also settle for t_rest before the optimizer's terminal cost. chosen: a fast push's object
    #   keeps sliding after the gripper stops; judging it in flight misleads the optimizer.
    #   (default true)
    # settle_before_terminal: true

    # n_min, n_max: fewest and most actions in a candidate (Alg. 2). chosen: 1 allows the single
    #   fast push of Fig. 1; 10 gives speeds down to ~0.06 m/s over 0.3 m. (default 1)
    # n_min: 1

    # see n_min (default 10)
    # n_max: 10

    # N, number of candidate sequences (Alg. 1). chosen: fast, medium and slow speeds. (default
    #   5)
    # n_candidates: 5

    # K, noisy rollouts per optimizer iteration (Alg. 3). paper: "e.g. K=8". (default 8)
    # k_samples: 8

    # Q, stochastic samples per candidate first action (Alg. 1). chosen: with Q = 10 a fast push
    #   that throws the object off 1 time in 10 often went unseen; on push-high seeds 0-9 TAMPC
    #   succeeded 10/10 (medium) and 9/10 (high) with Q = 20, against 8/10 and 8/10. (default
    #   20)
    # q_samples: 20

    # Successive halving over the Q samples (`TAMPC.evaluate_first_actions`): Q/4 each, then the
    #   better half twice as many, until the survivors have Q (60 of 100 outcomes for N = 5, Q =
    #   20). tuned on seeds 0-19 at medium, with the lookahead: push-high 20/20 with and
    #   without, push-low 20/20 with and without. (default true)
    # q_halving: true

    # Chance constraint (beyond the paper, `TAMPC.screen`): a candidate whose share of sampled
    #   next states with an object outside the safe zone exceeds this may not be chosen (where
    #   none qualifies, the least risky may). 1.0: off, the paper's rule. chosen with
    #   risk_confirm_samples on push-high tuning seeds 0-149 at medium (docs/planner.md, "Why
    #   TAMPC dropped the object"): 3 drops with the paper's rule, 4 with the constraint alone,
    #   1 with its confirmation samples. (default 0.0)
    # risk_unsafe_share: 0.0

    # More samples where the risk is: the candidate about to be chosen is first sampled this
    #   many more times per m/s of its first action's speed (rounded up), and the chance
    #   constraint judged over all its samples; one that fails gives way to the next best. The
    #   outcomes' tail is heavy and grows with speed (a 0.5 m/s push leaves the safe zone 1 time
    #   in 6, a 0.1 m/s push almost never), so Q = 20 often misses it. 0: no confirmation.
    #   chosen: 400 (80 more at 0.2 m/s, 200 at 0.5 m/s). (default 400.0)
    # risk_confirm_samples: 400.0

    # Confirmation samples only where the risk is: a candidate none of whose Q samples comes
    #   within this distance (m) of the edge it is judged against (the safe zone's, or the
    #   table's in the fallback) is judged on its Q samples alone. On a wide table most pushes
    #   end far from every edge, and their confirmation samples were most of the planning work.
    #   0: every candidate is confirmed (as before). Not adopted: 0.1 halved push-low's steps
    #   per decision but dropped one object and stalled another in 200 evaluation episodes at
    #   low, where confirming all keeps every one (docs/planner.md). (default 0.0)
    # risk_confirm_near_m: 0.0

    # The chance constraint counts a sample as unsafe this far (m) inside the safe zone already
    #   (an object at the margin has no safe push left on a narrow table). 0: off. Not adopted:
    #   0.01 kept 199 of 200 push-high tuning episodes at high against 197, but dropped 5 of 600
    #   evaluation episodes at low to high, as 0 does (docs/planner.md, "A buffer inside the
    #   safe zone"). (default 0.0)
    # risk_buffer_m: 0.0

    # Where no candidate meets the chance constraint: the constraint on dropping the object
    #   instead (off the table or fallen), over the candidates' first actions and their versions
    #   at half and a quarter of the speed, the fastest first (`TAMPC.fallback`). False: the
    #   least risky candidate by the safe zone, which from the margin was a fast push that threw
    #   the object. chosen on push-high tuning seeds 0-199 at high (docs/planner.md): 4 drops
    #   without, 2 with. (default true)
    # risk_fallback: true

    # The fallback judges each option's drops over at least this many samples (its Q and
    #   confirmation samples, more drawn where those are fewer). From the margin a push that
    #   drops the object 1-2 times in 100 passed its 20 + 400/m/s samples unseen while a slower
    #   one that never drops was next in line. 0: the confirmation samples only. Not adopted:
    #   200 (with risk_recovery=2) kept 13 of the 14 tuning episodes that reach the fallback
    #   against 11, but 6 of 10 such evaluation episodes against 8, at 3x the planning work
    #   (docs/planner.md, "More samples in the fallback"). (default 0)
    # risk_fallback_samples: 0

    # The order in which the fallback tries its options: "speed", the fastest first and by value
    #   within a speed (slow down only as far as keeping the object needs); "value", by value
    #   alone (the running cost over the option's samples plus the rest of its candidate's
    #   sequence, whose edge cost grows with the depth in the margin: the option whose whole
    #   plan brings the object back inward best). "speed": "value" kept 12 of the 14 tuning
    #   episodes that reach the fallback, against 11 (docs/planner.md). (default speed)
    # risk_fallback_order: speed

    # Where the target is in the margin: this many more candidates that push it back into the
    #   safe zone first (at 45 degrees to the centre line of its table rectangle, then to the
    #   goal: `Task.recovery_path`), of n_min to n_max actions like the others. The straight
    #   pushes to the goal barely point inward from there. 0: none (the paper's candidates
    #   only). Not tuned yet: 0. (default 0)
    # risk_recovery: 0

    # Parameter uncertainty in the samples (beyond the paper, `tamp_planner.prior`): a prior
    #   over the cell's model, by name (`prior.PRIORS`) or a YAML file in the style of a reality
    #   (friction_scale, mass_scale, table_friction_scale, size_error_m, com_offset_m), from
    #   which the planner draws param_variants model variants at its start; its Q samples (and
    #   confirmation samples) go round them. "none" (or ""): the nominal model only (the
    #   paper's). chosen: "centred" (friction and mass within a third either way) gained on
    #   every cell of the evaluation and lost on none: push-high drops 5 against 7 of 600,
    #   push-low 0 against 1 of 800, `lab` 98% against 94%, the worn cell 92% against 82% (those
    #   two against the planner before its fallback); at 0.3-0.5 s more per episode
    #   (docs/planner.md). (default centred)
    # param_prior: centred

    # see param_prior (default 4)
    # param_variants: 4

    # I_max, optimizer iterations (Alg. 3). chosen: enough to fix the straight line's aim.
    #   (default 6; clutter task: 3)
    # i_max: 6

    # C_thresh: stop optimizing once the avoidable cost (total minus n*k_act) is below this.
    #   chosen: the constant k_act per action cannot be optimized away, so it is left out.
    #   (default 0.05)
    # c_thresh: 0.05

    # Greedy update (Eq. 8) or MPPI-weighted (Eq. 9). paper: greedy for K=8. (default greedy)
    # update: greedy

    # lambda of Eq. 9. chosen: of the order of one action's cost. (default 1.0)
    # mppi_lambda: 1.0

    # Sampling std of the linear velocity variation, relative to the candidate's speed, and its
    #   floor (m/s). chosen: explores aim and speed in proportion to the push. (default 0.25)
    # nu_linear_rel: 0.25

    # see nu_linear_rel (default 0.01)
    # nu_linear_min: 0.01

    # Sampling std of the yaw-rate variation (rad/s). chosen. (default 0.2)
    # nu_yaw: 0.2

    # Sampling std of the finger velocity variation (m/s). chosen: 0. The candidates open the
    #   hand and the episode closes it for the grasp; the approach cost does not depend on the
    #   fingers, so sampling them (0.02 m/s was tried) only let them drift shut. (default 0.0)
    # nu_finger: 0.0

    # MPC's quasi-static pushing speed (m/s) (Sec. 7). chosen on tuning seeds 0-39: the fastest
    #   of 0.02, 0.03, 0.045 and 0.06 that kept success (push-high at b = 0, medium, high:
    #   40/40, 39/40, 39/40 at 0.06 against 40/40 each at 0.03, in 12.5 s instead of 27 s;
    #   push-low medium 40/40 both). 0.06 is also where quasi-static ends: an object of the
    #   lowest friction (mu 0.2) slides v^2 / (2 mu g) = 0.9 mm after the pusher stops. (default
    #   0.06)
    # mpc_speed: 0.06

    # MPC's horizon in actions. 0 (the default): derived at every decision, enough actions to
    #   cover the task's path from where it stands at mpc_speed (path length / (mpc_speed x
    #   dt)), as the paper's MPC plans to the goal. n >= 1: at most n (a fixed count of 10, 0.15
    #   m, fell short of the 0.30-0.37 m pushes, and its terminal cost then drove the optimizer
    #   to speed up). (default 0)
    # mpc_horizon: 0

    # MPC's speed ceiling (m/s): its optimizer never pushes faster, as the paper's MPC uses only
    #   slow actions (Sec. 1, 7); an object of mu 0.2 slides 2.6 mm after a push at 0.1 m/s. 0:
    #   no ceiling beyond max_linear_speed. chosen with mpc_speed (5/3 of it); at 0.03 m/s a
    #   ceiling of 0.05 changed no outcome on push-high tuning seeds 0-39 (40/40 with or without
    #   at b = 0 and medium), and without one actions reached 0.084. (default 0.1)
    # mpc_max_speed: 0.1

    # Beside the warm start, MPC also optimizes a fresh quasi-static sequence and keeps the
    #   cheaper. chosen on push-high tuning seeds 0-39 at b = 0: the warm start alone succeeded
    #   35/40 at 0.03 m/s and 37/40 at 0.06 (runs crept for 200 actions a few mm short of the
    #   goal, their cost below c_thresh, or dropped); with the fresh sequence, 40/40 at both.
    #   (default true)
    # mpc_fresh: true

    # Command limits of the planar gripper (m/s, rad/s, m/s). chosen: UR5 tool speeds. (default
    #   1.0)
    # max_linear_speed: 1.0

    # see max_linear_speed (default 1.5)
    # max_yaw_rate: 1.5

    # see max_linear_speed (default 0.1)
    # max_finger_speed: 0.1

    # Physics threads for batched rollouts; None = every core. chosen. (default 0, standing for
    #   None)
    # nthread: 0

    # Decide during the previous action (`tamp_planner.lookahead`): prepare decision k+1 from
    #   the resting state the planning world predicts for action k, then keep it when the
    #   observation is within lookahead_keep_m (m) of the prediction, re-evaluate its candidates
    #   within lookahead_replan_m, and re-plan beyond. False: every decision from scratch once
    #   the objects rest. tuned on TAMPC at medium, push-high seeds 0-19 and push-changing seeds
    #   0-9: re-planning beyond 1, 2 and 5 cm and never gave 20/20 and 9/10, 19/20 and 10/10,
    #   20/20 and 10/10, 20/20 (push-high only); 5 cm re-plans 9% of the decisions (1 cm: 66%).
    #   A prediction error below 2 mm is rare at medium (3 in 100). (default true)
    # lookahead: true

    # see lookahead (default 0.002)
    # lookahead_keep_m: 0.002

    # see lookahead (default 0.05)
    # lookahead_replan_m: 0.05

    # A re-evaluation judges only the prepared candidates of the K least values again (0: all),
    #   and all of them where none of those K meets the chance constraint (the fallback then has
    #   every candidate). The repair's Q samples are proportional to K. tuned: 3 on push-high
    #   tuning seeds 0-29 (a re-evaluation 19-34% shorter, success as before on evaluation
    #   seeds, docs/planner.md); with lookahead_at_rest, on tuning seeds 0-19/0-9, 74% of
    #   push-high's repairs and 26% of clutter's fit in t_rest (0: 22%, 3%) with every episode
    #   kept (`results/lookahead/rest/tune`). (default 3)
    # lookahead_reevaluate_top: 3

    # Prepare for the distribution, not for one point (issue 26): beside the decision from the
    #   predicted resting state, decisions from K - 1 representative outcomes of the chosen
    #   action's Q samples (`lookahead.representatives`: greedy k-medoids under the prediction
    #   error), and the nearest of them repaired once the objects rest. Over ROS a further
    #   decision is prepared only where one as long as the last fits before the action is
    #   expected to end (as long as the last one took); in-process all K are, and what outlasts
    #   the action is waited for. 1: the predicted state only (as before). Measured and left
    #   off: 1. K = 4 halved the prediction error (16 to 9 mm) but its decisions outlast the
    #   action on 2 cores (docs/planner.md). (default 1)
    # lookahead_prepare: 1

    # Repair at rest (issue 26): observe the objects as soon as they all rest after the push,
    #   within t_rest, and repair the prepared decision from that observation during what is
    #   left of t_rest, not once t_rest is over. Where they move again before t_rest ends (over
    #   ROS), the repair is made again from the last observation. False: the observation at
    #   t_rest's end, as before. chosen: in-process the objects rest a median 0.04-0.07 s after
    #   the push's end (90th percentile 0.11-0.21 s), so about 0.3 s of each t_rest is free for
    #   the repair. On tuning seeds (TAMPC at medium, 0-19 push-high, 0-9 push-changing and
    #   clutter, `results/lookahead/rest/tune`) it kept every object as before, and the robot
    #   waited 21% of push-high's time instead of 34%, 56% of push-changing's instead of 61% (1
    #   thread per episode, on the work clock). (default true)
    # lookahead_at_rest: true

    # Over ROS, begin the first decision from the scene as its file gives it while the episode
    #   starts (the recorder's match, the first poses), and repair it for the first observation
    #   like a prepared one (`Lookahead.anticipate`). In-process nothing starts before the first
    #   observation, so it does nothing there. chosen: the robot waits for the first decision in
    #   full without it (0.3-1.8 s; docs/planner.md). (default true)
    # lookahead_first_from_scene: true

    # Plan in a process of its own (`tamp_planner.remote`, issue 26): the planner's Python work
    #   then holds no lock of the node's, so over ROS the next decision is prepared from the
    #   start of the action, beside the command stream, rather than once its command has been
    #   streamed. The decisions are the same. Off here, on in the planner node
    #   (`ros.planner_params.NODE_SETTINGS`): with the repair at rest, `make demo`'s total was
    #   1.45x its execution with it against 2.25x without (docs/planner.md). (default false;
    #   this node: true, over any task's)
    # planner_process: true

    # w_e, edge cost weight. chosen: one sample outside the safe zone must outweigh several
    #   extra actions (k_act), so that risky fast pushes lose on narrow tables. (default 100.0)
    # weights.w_edge: 100.0

    # k in w_e*exp(k*d_P) (1/m). chosen: cost grows e-fold every 2.5 cm past the safe zone.
    #   (default 40.0)
    # weights.k_edge: 40.0

    # w_s, environment disturbance weight (1/m^2). chosen: small; motion of other objects.
    #   (default 1.0)
    # weights.w_disturb: 1.0

    # k_act, constant cost per action. chosen: the unit against which time is traded. (default
    #   1.0)
    # weights.k_act: 1.0

    # w_f, terminal cost weight (1/m^2). chosen: 3 cm outside the goal costs about one action.
    #   (default 1000.0)
    # weights.w_final: 1000.0

    # w_phi, weight of the gripper-to-target angle in the grasp terminal cost (m^2/rad^2).
    #   (default 0.05)
    # weights.w_phi: 0.05

    # Physics step h (s). chosen: the largest step whose planning error against a 1 ms reference
    #   stays bounded (tests/core/test_physics_accuracy.py); speed is mostly physics. (default
    #   0.005; clutter task: 0.01)
    # physics.timestep: 0.005

    # tau, the period over which the variance b*||u|| of Eq. 11 accrues (s): a physics step h
    #   gets variance b*||u||*h/tau, so the spread does not depend on h. chosen (the paper gives
    #   no step): docs/results.md ("How the chosen constants were chosen") (default 0.05)
    # physics.noise_period: 0.05

    # r in ||u|| = ||(vx, vy, r*yaw_rate, finger_rate)||: the yaw rate enters the noise as the
    #   speed of the fingertips (m). chosen: docs/results.md ("How the chosen constants ...")
    #   (default 0.075)
    # physics.noise_yaw_radius: 0.075

    # Objects get the noise only while the gripper's centre is within this distance (m) of them
    #   (plus their footprint radius); None = every object at every step, as Eq. 11 reads.
    #   chosen: None for push, 0.15 for clutter: docs/results.md ("How the chosen constants
    #   ...") (default 0.0, standing for None; clutter task: 0.15)
    # physics.noise_reach: 0.0

    # Constraint solver iterations. chosen: contacts here are few and simple. (default 30)
    # physics.solver_iterations: 30

    # Gain of the gripper's velocity actuators (N*s/m, N*m*s/rad). chosen: tracks the commanded
    #   velocity within a few ms against the heaviest object (0.8 kg). (default 800.0)
    # physics.gripper_kv: 800.0

    # Friction of the table surface; MuJoCo takes the larger of two touching geoms, so a low
    #   table value lets each object's own coefficient (0.2-0.6) govern. chosen. (default 0.1)
    # physics.table_friction: 0.1

    # Friction of the gripper's palm and fingers. chosen: rubber-padded fingers. (default 0.8)
    # physics.gripper_friction: 0.8
