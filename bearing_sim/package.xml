<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>bearing_sim</name>
  <version>0.1.0</version>
  <description>Gearbox test-rig emulator: speed profile node, multi-body rolling-element bearing model (Leturiondo et al. 2016), simulation node publishing accelerometer streams.</description>
  <maintainer email="maintainers@bearing-rig.invalid">bearing-rig maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>bearing_msgs</exec_depend>
  <exec_depend>bearing_common</exec_depend>
  <exec_depend>bearing_bag</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>python3-numba</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
