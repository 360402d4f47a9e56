<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>hilare_sim</name>
  <version>0.1.0</version>
  <description>The simulated Hilare2: worlds, robot profiles, laser, sonar ring, kinematics.</description>
  <maintainer email="hilare2@example.org">Hilare2 ROS 2 team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>hilare</exec_depend>
  <exec_depend>hilare_avoid</exec_depend>
  <exec_depend>hilare_sbc</exec_depend>
  <exec_depend>hilare_band</exec_depend>
  <exec_depend>hilare_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
