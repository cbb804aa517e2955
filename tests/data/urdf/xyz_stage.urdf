<?xml version="1.0"?>
<!--
Hand-made Cartesian stage for the soft-fixture tests: three prismatic joints along x, y, z carry
a tool whose shaft is the tool frame's z axis. The tool never rotates, so a sideways push on it
moves the shaft through a port without pivoting: the port's band alone resists it.
Written for this project (no upstream, no license restriction).
-->
<robot name="xyz_stage">
  <link name="base" />
  <link name="carriage_x" />
  <link name="carriage_y" />
  <link name="tool" />
  <joint name="x" type="prismatic">
    <parent link="base" />
    <child link="carriage_x" />
    <origin xyz="0 0 0" rpy="0 0 0" />
    <axis xyz="1 0 0" />
    <limit lower="-0.5" upper="0.5" effort="1" velocity="1" />
  </joint>
  <joint name="y" type="prismatic">
    <parent link="carriage_x" />
    <child link="carriage_y" />
    <origin xyz="0 0 0" rpy="0 0 0" />
    <axis xyz="0 1 0" />
    <limit lower="-0.5" upper="0.5" effort="1" velocity="1" />
  </joint>
  <joint name="z" type="prismatic">
    <parent link="carriage_y" />
    <child link="tool" />
    <origin xyz="0 0 0" rpy="0 0 0" />
    <axis xyz="0 0 1" />
    <limit lower="-0.5" upper="0.5" effort="1" velocity="1" />
  </joint>
</robot>
