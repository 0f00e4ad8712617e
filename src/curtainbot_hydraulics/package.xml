<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>curtainbot_hydraulics</name>
  <version>0.1.0</version>
  <description>Hydraulics driver of CurtainBot: joint commands to the 30 cylinders over CAN (python-can) through the motion controller, with safety and a simulated motion controller for the mock bus.</description>
  <maintainer email="controls@curtainbot.dev">CurtainBot controls team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>curtainbot_model</exec_depend>
  <exec_depend>curtainbot_msgs</exec_depend>
  <exec_depend>curtainbot_ros_tools</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-can</exec_depend>
  <exec_depend>python3-cantools-pip</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-scipy</test_depend>
  <test_depend>python3-yaml</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
