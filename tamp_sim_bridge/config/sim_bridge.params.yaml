# tamp-sim-bridge (node tamp_sim_bridge): its parameters, as a ROS 2 parameter file. Generated
#   from tamp_sim_bridge.params.BridgeParams by `python -m tamp_planner.ros.params_example`:
#   change the scheme and rerun it, not this file.
#
# Use: tamp-sim-bridge --ros-args --params-file sim_bridge.params.yaml [-p NAME:=VALUE ...], or
#   tamp-bringup --params-file FILE (one file may hold the sections of several nodes, and /**
#   for all; bringup's own flags win over it).
#
# Each parameter is set to its default, a REQUIRED one to an example value. Values are typed as
#   rcl types them: 1.0 is a number, "1.0" text; a number parameter takes an integer too.
#
# The planner settings physics.* of tamp_planner.config, by flat name, are commented out: unset,
#   each takes the scene task's default (said where a task has its own); uncomment one to set
#   it.
tamp_sim_bridge:
  ros__parameters:

    # REQUIRED (no default; the value here is an example): the scene YAML the execution world is
    #   built from (settable at run time)
    scene_file: scene.yaml

    # the episode's seed (its execution and sensing streams; settable at run time) (default 0)
    seed: 0

    # noise slope b of Eq. 11: a level name (none, low, medium, high) or a number (default
    #   medium)
    uncertainty: medium

    # sim s per wall s; other than 1: the bridge publishes /clock (default 1.0)
    real_time_factor: 1.0

    # pose and joint-state rate (Hz of sim time) (default 120.0)
    pose_rate_hz: 120.0

    # noise on object x, y (m) and yaw (rad); 0: the reality's (default 0.0)
    pose_noise_std: 0.0

    # capture to publish delay (sim s); 0: the reality's (default 0.0)
    pose_latency_s: 0.0

    # how the cell differs from the planner's model: a preset (exact, mild, lab) or a YAML file
    #   (default exact)
    reality: exact

    # wall s without a command, then the gripper stops (default 0.1)
    watchdog_s: 0.1

    # commands are clamped to this linear speed (m/s) (default 1.0)
    max_linear_speed: 1.0

    # commands are clamped to this yaw rate (rad/s) (default 1.5)
    max_yaw_rate: 1.5

    # commands are clamped to this finger speed (m/s) (default 0.1)
    max_finger_speed: 0.1

    # the gripper is kept within the table plus this margin (m) (default 0.1)
    workspace_margin: 0.1

    # --- planner settings (tamp_planner.config), commented out ---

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
