"""The ROS 2 shell of the planner: one node toolkit for the planner node, the sim bridge
and the UR5 driver.

- `interface`: topic names, QoS and frames in one place, and the message conversions;
- `params`: the typed parameter scheme (no rclpy);
- `params_file`: ROS 2 parameter files read as rcl reads them (no rclpy);
- `params_example`: the nodes' example parameter files, from their schemes (no rclpy);
- `planner_params`: the planner node's parameters (no rclpy);
- `priority`: raised niceness for the threads that stop the robot (no rclpy);
- `runner`: one `main` for every node (signals, malformed --ros-args, exit codes) and the
  executor loop;
- `markers`: /tamp/plan and /tamp/status;
- `execution`: the execution side of the episode loop over topics;
- `planner_node`: `tamp-planner-node`.

The planning core (the rest of tamp_planner) imports none of it.
"""
