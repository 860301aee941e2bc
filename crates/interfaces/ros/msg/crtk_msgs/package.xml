<?xml version="1.0"?>
<!-- A package marker so that message generators (roslibrust's codegen, genmsg) find crtk_msgs here. -->
<package format="2">
  <name>crtk_msgs</name>
  <version>0.0.0</version>
  <description>Message definitions of crtk_msgs used by ambf-force-ros (see ../README.md).</description>
  <maintainer email="none@invalid">ambf-force</maintainer>
  <license>MIT</license>
  <buildtool_depend>catkin</buildtool_depend>
</package>
