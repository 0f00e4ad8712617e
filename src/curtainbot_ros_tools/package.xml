<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>curtainbot_ros_tools</name>
  <version>0.1.0</version>
  <description>Graph checks for CurtainBot's nodes: a node refuses to start when its fully qualified name is already on the graph, warns (log and diagnostics) when a second publisher appears on one of its command inputs, and drives managed (lifecycle) nodes' transitions.</description>
  <maintainer email="controls@curtainbot.dev">CurtainBot controls team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>lifecycle_msgs</exec_depend>
  <exec_depend>curtainbot_msgs</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
