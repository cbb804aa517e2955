<?xml version="1.0"?>
<!--
A 2-link planar arm (L1 = 0.3 m, L2 = 0.2 m, both joints about +z) whose links carry URDF
visual geometry of every kind: a box, a cylinder, a sphere and a mesh (which vfkit view lists
but does not draw). For tests/view_test.cpp and tests/browser/view_test.mjs.
Written for this project (no upstream, no license restriction).
-->
<robot name="visual_arm">
  <material name="steel"><color rgba="0.6 0.6 0.65 1" /></material>
  <link name="base">
    <visual>
      <origin xyz="0 0 -0.02" rpy="0 0 0" />
      <geometry><cylinder radius="0.05" length="0.04" /></geometry>
      <material name="steel" />
    </visual>
  </link>
  <link name="link1">
    <visual>
      <origin xyz="0.15 0 0" rpy="0 0 0" />
      <geometry><box size="0.3 0.04 0.04" /></geometry>
      <material name="orange"><color rgba="0.9 0.5 0.1 1" /></material>
    </visual>
  </link>
  <link name="link2">
    <visual>
      <origin xyz="0.1 0 0" rpy="0 1.5707963 0" />
      <geometry><cylinder radius="0.015" length="0.2" /></geometry>
    </visual>
    <visual>
      <geometry><mesh filename="package://visual_arm/meshes/link2.stl" scale="1 1 1" /></geometry>
    </visual>
  </link>
  <link name="tip">
    <visual>
      <geometry><sphere radius="0.02" /></geometry>
    </visual>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base" />
    <child link="link1" />
    <origin xyz="0 0 0" rpy="0 0 0" />
    <axis xyz="0 0 1" />
    <limit lower="-3.14159" upper="3.14159" effort="1" velocity="1" />
  </joint>
  <joint name="j2" type="revolute">
    <parent link="link1" />
    <child link="link2" />
    <origin xyz="0.3 0 0" rpy="0 0 0" />
    <axis xyz="0 0 1" />
    <limit lower="-3.14159" upper="3.14159" effort="1" velocity="1" />
  </joint>
  <joint name="tip_fixed" type="fixed">
    <parent link="link2" />
    <child link="tip" />
    <origin xyz="0.2 0 0" rpy="0 0 0" />
  </joint>
</robot>
