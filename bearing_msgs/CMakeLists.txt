cmake_minimum_required(VERSION 3.8)
project(bearing_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/AccelerometerBlock.msg"
  "msg/ShaftState.msg"
  "msg/Tachometer.msg"
  "msg/Spectrum.msg"
  "msg/OrderTrack.msg"
  "msg/FaultDetection.msg"
  "msg/BearingHealth.msg"
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
