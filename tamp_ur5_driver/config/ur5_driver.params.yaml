# tamp-ur5-driver (node tamp_ur5_driver): its parameters, as a ROS 2 parameter file. Generated
#   from tamp_ur5_driver.params.DriverParams by `python -m tamp_planner.ros.params_example`:
#   change the scheme and rerun it, not this file.
#
# Use: tamp-ur5-driver --ros-args --params-file ur5_driver.params.yaml [-p NAME:=VALUE ...], or
#   tamp-bringup --params-file FILE (one file may hold the sections of several nodes, and /**
#   for all; bringup's own flags win over it).
#
# Each parameter is set to its default, a REQUIRED one to an example value. Values are typed as
#   rcl types them: 1.0 is a number, "1.0" text; a number parameter takes an integer too.
tamp_ur5_driver:
  ros__parameters:

    # REQUIRED (no default; the value here is an example): the UR controller (RTDE, dashboard,
    #   URCap)
    robot_ip: 192.0.2.10

    # REQUIRED (no default; the value here is an example): the Motive machine streaming NatNet
    mocap_server: 192.0.2.20

    # REQUIRED (no default; the value here is an example): its objects are the bodies the
    #   planner needs
    scene_file: scene.yaml

    # REQUIRED (no default; the value here is an example): the cell's calibration YAML (see
    #   config/calibration.example.yaml)
    calibration_file: calibration.yaml
