<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tf2_msgs</name>
  <version>0.36.14</version>
  <description>
    The pip set-up's copy of the one message of ROS 2 Jazzy's tf2_msgs that shroudfan_sim
    publishes (TFMessage, defined exactly as the distribution's, so the type on the wire is
    the real one). Built by `make setup` only: a ROS install uses the distribution's
    tf2_msgs (COLCON_IGNORE in the parent directory keeps colcon away from this copy).
  </description>
  <maintainer email="maintainers@shroudfan-sim.org">shroudfan_sim maintainers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>geometry_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
