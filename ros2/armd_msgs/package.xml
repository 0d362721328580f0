<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>armd_msgs</name>
  <version>0.1.0</version>
  <description>
    Message definitions of the custom topics armd records (/joint_desired, /controller,
    /timing, /events, /status). The .msg files are the ros2msg schema text the recorder writes
    into every MCAP file (checked by core/tests/armd_msgs.rs), so a recording plays back with
    ros2 bag play into nodes built against this package.
  </description>
  <maintainer email="armd@example.invalid">armd developers</maintainer>
  <license>MIT OR Apache-2.0</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>builtin_interfaces</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
