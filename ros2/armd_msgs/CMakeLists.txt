cmake_minimum_required(VERSION 3.8)
project(armd_msgs)

# The .msg files are the schema text armd's recorder writes (core/src/record/schema.rs);
# core/tests/armd_msgs.rs fails when they diverge.
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/JointReference.msg"
  "msg/ControllerState.msg"
  "msg/CycleTiming.msg"
  "msg/Event.msg"
  "msg/Status.msg"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
