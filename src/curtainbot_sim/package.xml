<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>curtainbot_sim</name>
  <version>0.1.0</version>
  <description>The simulated CurtainBot: MuJoCo physics behind the simulated motion controller on the mock CAN bus, the scenarios of the paper's experiments.</description>
  <maintainer email="controls@curtainbot.dev">CurtainBot controls team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>curtainbot_model</exec_depend>
  <exec_depend>curtainbot_msgs</exec_depend>
  <exec_depend>curtainbot_hydraulics</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-mujoco-pip</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
