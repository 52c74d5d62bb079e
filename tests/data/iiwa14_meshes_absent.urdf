<?xml version="1.0"?>
<!-- A KUKA LBR iiwa 14 R820 for the tests of URDFs whose meshes are not at hand: joint offsets, axes, axis ranges
     and speeds from KUKA's specification of the LBR iiwa 14 R820 (offsets 0.36, 0.42, 0.40, 0.126 m between the
     axis crossings); written for repik. Every link names a collision and a visual mesh of a package
     "iiwa_description" that is deliberately not shipped: the kinematics and limits load, the geometry does not. -->
<robot name="iiwa14">
  <link name="iiwa_link_0">
    <visual><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_0.stl"/></geometry></visual>
    <collision><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/collision/link_0.stl"/></geometry></collision>
  </link>
  <link name="iiwa_link_1">
    <visual><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_1.stl"/></geometry></visual>
    <collision><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/collision/link_1.stl"/></geometry></collision>
  </link>
  <link name="iiwa_link_2">
    <visual><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_2.stl"/></geometry></visual>
    <collision><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/collision/link_2.stl"/></geometry></collision>
  </link>
  <link name="iiwa_link_3">
    <visual><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_3.stl"/></geometry></visual>
    <collision><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/collision/link_3.stl"/></geometry></collision>
  </link>
  <link name="iiwa_link_4">
    <visual><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_4.stl"/></geometry></visual>
    <collision><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/collision/link_4.stl"/></geometry></collision>
  </link>
  <link name="iiwa_link_5">
    <visual><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_5.stl"/></geometry></visual>
    <collision><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/collision/link_5.stl"/></geometry></collision>
  </link>
  <link name="iiwa_link_6">
    <visual><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_6.stl"/></geometry></visual>
    <collision><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/collision/link_6.stl"/></geometry></collision>
  </link>
  <link name="iiwa_link_7">
    <visual><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/visual/link_7.stl"/></geometry></visual>
    <collision><geometry><mesh filename="package://iiwa_description/meshes/iiwa14/collision/link_7.stl"/></geometry></collision>
  </link>
  <link name="iiwa_link_ee"/>
  <joint name="iiwa_joint_1" type="revolute">
    <parent link="iiwa_link_0"/>
    <child link="iiwa_link_1"/>
    <origin xyz="0 0 0.1575" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="300" velocity="1.483530"/>
  </joint>
  <joint name="iiwa_joint_2" type="revolute">
    <parent link="iiwa_link_1"/>
    <child link="iiwa_link_2"/>
    <origin xyz="0 0 0.2025" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="300" velocity="1.483530"/>
  </joint>
  <joint name="iiwa_joint_3" type="revolute">
    <parent link="iiwa_link_2"/>
    <child link="iiwa_link_3"/>
    <origin xyz="0 0 0.2045" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="300" velocity="1.745329"/>
  </joint>
  <joint name="iiwa_joint_4" type="revolute">
    <parent link="iiwa_link_3"/>
    <child link="iiwa_link_4"/>
    <origin xyz="0 0 0.2155" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="300" velocity="1.308997"/>
  </joint>
  <joint name="iiwa_joint_5" type="revolute">
    <parent link="iiwa_link_4"/>
    <child link="iiwa_link_5"/>
    <origin xyz="0 0 0.1845" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.967060" upper="2.967060" effort="300" velocity="2.268928"/>
  </joint>
  <joint name="iiwa_joint_6" type="revolute">
    <parent link="iiwa_link_5"/>
    <child link="iiwa_link_6"/>
    <origin xyz="0 0 0.2155" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.094395" upper="2.094395" effort="300" velocity="2.356194"/>
  </joint>
  <joint name="iiwa_joint_7" type="revolute">
    <parent link="iiwa_link_6"/>
    <child link="iiwa_link_7"/>
    <origin xyz="0 0 0.081" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.054326" upper="3.054326" effort="300" velocity="2.356194"/>
  </joint>
  <joint name="iiwa_joint_ee" type="fixed">
    <parent link="iiwa_link_7"/>
    <child link="iiwa_link_ee"/>
    <origin xyz="0 0 0.045" rpy="0 0 0"/>
  </joint>
</robot>
