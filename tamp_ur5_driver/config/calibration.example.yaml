# Calibration of the UR5 + Robotiq + OptiTrack cell for tamp-ur5-driver.
# Frames: `table` has its origin at the centre of the table top, x along the table's long
# side, z up. Units: metres, radians, seconds. Every field is checked when the driver starts;
# a bad or unknown field stops it with a message naming the field. Fields marked (required)
# have no default; the others show their defaults.

base_in_table:            # (required) the pose of the UR5 base frame in the table frame
  xyz: [0.0, -0.60, 0.0]  #   position of the base origin (m)
  rpy: [0.0, 0.0, 1.5708] #   roll, pitch, yaw of the base axes (rad, fixed axes x then y then z)

mocap_in_table:           # (required) the pose of Motive's world frame in the table frame
  xyz: [0.0, 0.0, 0.0]    #   where Motive's ground-plane origin lies (m)
  rpy: [1.5708, 0.0, 0.0] #   Motive streams y-up by default: +90 deg about x makes it z-up

tool:
  height: 0.03            # (required) TCP height above the table top while pushing (m)
  yaw_offset: 0.0         # planar yaw = heading of the TCP x axis in the table + this (rad)
  height_tolerance: 0.02  # the TCP further than this from `height`: fault, no motion (m)
  tilt_tolerance: 0.1     # the TCP z axis further than this from straight down: fault (rad)

limits:                   # enforced on every command, whoever sent it
  max_linear_speed: 0.3           # (required) tool speed in the table plane (m/s)
  max_angular_speed: 1.0          # (required) yaw rate (rad/s)
  max_linear_acceleration: 1.0    # (required) change of the planar velocity (m/s^2)
  max_angular_acceleration: 4.0   # (required) change of the yaw rate (rad/s^2)
  workspace:                      # (required) box the TCP stays in (table frame, m)
    x: [-0.45, 0.45]
    y: [-0.35, 0.35]
  max_finger_speed: 0.05          # (required) finger speed (m/s per finger)
  stop_deceleration: 2.0          # deceleration of speedStop (m/s^2)

gripper:                  # Robotiq 2F through its URCap socket on the robot controller
  enabled: true
  port: 63352
  max_opening: 0.0425     # opening per finger at POS 0 (m): 2F-85 has an 85 mm stroke
  speed_range: [0.01, 0.075]  # finger speed at SPE 0 and SPE 255 (m/s per finger)
  force: 100              # FOR register (0-255)
  rate_hz: 25.0           # position polling and command rate

mocap:                    # OptiTrack Motive streaming NatNet in unicast mode
  command_port: 1510
  local_address: ""       # this machine's address towards Motive; "" = the one on the route
  timeout: 0.5            # no frame for this long: motion capture lost, reconnect (s)
  bodies: []              # Motive rigid body names to publish; [] = all of them

robot:
  control_rate_hz: 125.0  # the controller's rate: 125 for a CB3 UR5, 500 for an e-Series
  watchdog_hz: 10.0       # RTDE watchdog: the controller stops the arm without an update this often
  hold_gain: 2.0          # gain of the corrections that hold the TCP height and tilt (1/s)
  max_hold_speed: 0.02    # cap of those corrections (m/s; x5 in rad/s for the tilt)
