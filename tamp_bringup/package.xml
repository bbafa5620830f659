<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tamp_bringup</name>
  <version>0.1.0</version>
  <description>Bringup of the TAMP stack: nodes, MCAP recording, its check, replay, snapshots.</description>
  <maintainer email="tamp@example.org">TAMP maintainers</maintainer>
  <license>Apache-2.0</license>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>tamp_planner</exec_depend>
  <exec_depend>tamp_sim_bridge</exec_depend>
  <exec_depend>tamp_ur5_driver</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
