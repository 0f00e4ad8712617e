<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>curtainbot_estimation</name>
  <version>0.1.0</version>
  <description>State estimation of CurtainBot's base from what the machine measures: an error-state EKF with IMU propagation, gyro and accelerometer biases and the stance feet measured by leg kinematics.</description>
  <maintainer email="controls@curtainbot.dev">CurtainBot controls team</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>curtainbot_model</exec_depend>
  <exec_depend>curtainbot_msgs</exec_depend>
  <exec_depend>curtainbot_ros_tools</exec_depend>
  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>pinocchio</exec_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
