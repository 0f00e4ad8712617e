<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>curtainbot_bringup</name>
  <version>0.1.0</version>
  <description>Starting CurtainBot's graphs: one description per graph (sim, robot) as plain data, the ros2 launch files built from it, and run_graph, a launch-free runner that starts the same processes with the same parameter files.</description>
  <maintainer email="controls@curtainbot.dev">CurtainBot controls team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>curtainbot_model</exec_depend>
  <exec_depend>curtainbot_wbc</exec_depend>
  <exec_depend>curtainbot_planner</exec_depend>
  <exec_depend>curtainbot_hydraulics</exec_depend>
  <exec_depend>curtainbot_sim</exec_depend>
  <exec_depend>curtainbot_estimation</exec_depend>
  <exec_depend>curtainbot_bags</exec_depend>
  <exec_depend>curtainbot_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>curtainbot_ros_tools</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ros2launch</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
