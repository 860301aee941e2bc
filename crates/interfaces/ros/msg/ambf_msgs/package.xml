<?xml version="1.0"?>
<!-- A package marker so that message generators (roslibrust's codegen, genmsg) find ambf_msgs here. -->
<package format="2">
  <name>ambf_msgs</name>
  <version>0.0.0</version>
  <description>Message definitions of ambf_msgs used by ambf-force-ros (see ../README.md).</description>
  <maintainer email="none@invalid">ambf-force</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
</package>
