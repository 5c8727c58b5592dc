<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>bearing_common</name>
  <version>0.1.0</version>
  <description>Leaf package of the bearing rig: the bearing catalog (geometry, material, lubricant, masses; kinematic fault frequencies), SI units and constants, and the node helpers every executable uses (parameter declaration and errors, start/stop and exit codes).</description>
  <maintainer email="maintainers@bearing-rig.invalid">bearing-rig maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>builtin_interfaces</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
