cmake_minimum_required(VERSION 3.16)
project(curtainbot_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(action_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TrunkTarget.msg"
  "msg/EndEffectorTarget.msg"
  "msg/FootTarget.msg"
  "msg/SwingFootTargets.msg"
  "msg/JointCommand.msg"
  "msg/WbcLevelStatus.msg"
  "msg/TaskError.msg"
  "msg/ContactForce.msg"
  "msg/WbcStatus.msg"
  "msg/CylinderState.msg"
  "msg/CylinderStates.msg"
  "msg/Fault.msg"
  "msg/GripperState.msg"
  "msg/DriverStatus.msg"
  "msg/NodeInstance.msg"
  "msg/FootContacts.msg"
  "action/InstallPanel.action"
  "action/TurnInPlace.action"
  "action/WalkTo.action"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs action_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
