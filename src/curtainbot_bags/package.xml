<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>curtainbot_bags</name>
  <version>0.1.0</version>
  <description>Bags of the CurtainBot graph: a rosbag2 MCAP recorder (rosbags), a report of tracking, contact, cylinder, timing and CAN metrics with plots, replay onto the topics, and a regression of the WBC core over recorded inputs.</description>
  <maintainer email="controls@curtainbot.dev">CurtainBot controls team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>curtainbot_model</exec_depend>
  <exec_depend>curtainbot_msgs</exec_depend>
  <exec_depend>curtainbot_wbc</exec_depend>
  <exec_depend>curtainbot_hydraulics</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-can</exec_depend>
  <exec_depend>curtainbot_ros_tools</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
