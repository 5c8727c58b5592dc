<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>bearing_foxglove</name>
  <version>0.1.0</version>
  <description>Live view of the rig in Foxglove: foxglove_bridge (Foxglove WebSocket protocol, subprotocols foxglove.sdk.v1 and foxglove.websocket.v1 on one port, every topic as a ros2msg/cdr channel, raw CDR forwarding, subscriptions only while a client asks, a send queue per client) and a Foxglove layout for one rig.</description>
  <maintainer email="maintainers@bearing-rig.invalid">bearing-rig maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>bearing_common</exec_depend>
  <exec_depend>bearing_bag</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
