<?xml version="1.0"?>
<!-- Planar pendulum with 3 unit links (Dulęba and Karcz-Dulęba 2017, eq. 40): revolute joints about z with
     relative angles, joint 1 at the origin of the base frame, the tip 1 m beyond the last joint along the
     last link's x axis. Unlimited (continuous) joints, as in the paper. Written for repik; load it with
     repik.UrdfArm(repik.urdf.packaged_urdf("pendulum3"), "tip", axes="xy") to get PlanarArm((1.0, 1.0, 1.0)). -->
<robot name="pendulum3">
  <link name="base"/>
  <link name="link1"/>
  <link name="link2"/>
  <link name="link3"/>
  <link name="tip"/>
  <joint name="joint1" type="continuous">
    <parent link="base"/>
    <child link="link1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="joint2" type="continuous">
    <parent link="link1"/>
    <child link="link2"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="joint3" type="continuous">
    <parent link="link2"/>
    <child link="link3"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="tip_joint" type="fixed">
    <parent link="link3"/>
    <child link="tip"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
  </joint>
</robot>
