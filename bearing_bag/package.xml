<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>bearing_bag</name>
  <version>0.1.0</version>
  <description>rosbag2-compatible MCAP bags (what ros2 bag record -s mcap writes in Jazzy): writer, reader, repair, converters and loaders of real bearing recordings (CWRU, MFPT, CSV, WAV), and the recorder, player, bag_convert and bag_repair executables.</description>
  <maintainer email="maintainers@bearing-rig.invalid">bearing-rig maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>bearing_common</exec_depend>
  <exec_depend>bearing_msgs</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-zstandard</exec_depend>
  <exec_depend>python3-lz4</exec_depend>
  <!-- not in rosdep's base keys: pip packages (requirements-common.txt pins them) -->
  <exec_depend>python3-mcap-pip</exec_depend>
  <exec_depend>python3-rosbags-pip</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
