<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>bearing_fleet</name>
  <version>0.1.0</version>
  <description>A fleet of emulated rigs: the fleet launcher (one YAML file, every node of every rig as its own process, watched and stopped cleanly) and fleet_monitor, a per-rig aggregator of /diagnostics on /diagnostics_agg.</description>
  <maintainer email="maintainers@bearing-rig.invalid">bearing-rig maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>bearing_msgs</exec_depend>
  <exec_depend>bearing_common</exec_depend>
  <exec_depend>bearing_bag</exec_depend>
  <exec_depend>bearing_sim</exec_depend>
  <exec_depend>bearing_diag</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- launch/fleet.launch.py only (a ROS 2 installation; not on PyPI) -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <test_depend>python3-pytest</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
