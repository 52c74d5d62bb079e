<?xml version="1.0"?>
<!--
  A 7-joint redundant arm with the kinematics of the Franka Emika Panda, written for repik from the
  manufacturer's published modified (Craig) Denavit-Hartenberg table and joint limits
  (https://frankaemika.github.io/docs/control_parameters.html). Kinematics only: no meshes, no inertia.

  Velocity limits (<limit velocity>, rad/s): 2.175 for joints 1-4, 2.61 for joints 5-7. The <limit
  acceleration> attribute is not part of the URDF format (parsers ignore it; repik reads it): the joint
  acceleration limits of Franka's robot-and-interface specifications (same page), 15, 7.5, 10, 12.5, 15, 20,
  20 rad/s^2 for joints 1 to 7.

  Modified DH, T_{i-1,i} = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(theta_i) TransZ(d_i):

    joint   a [m]     d [m]    alpha [rad]   limits [rad]
    1       0         0.333    0             -2.8973 .. 2.8973
    2       0         0        -pi/2         -1.7628 .. 1.7628
    3       0         0.316    pi/2          -2.8973 .. 2.8973
    4       0.0825    0        pi/2          -3.0718 .. -0.0698
    5       -0.0825   0.384    -pi/2         -2.8973 .. 2.8973
    6       0         0        pi/2          -0.0175 .. 3.7525
    7       0.088     0        pi/2          -2.8973 .. 2.8973
    flange  0         0.107    0             (fixed)

  RotZ(theta) and TransZ(d) commute, so each row is the URDF joint origin
  xyz = (a, -d sin(alpha), d cos(alpha)), rpy = (alpha, 0, 0), followed by the rotation about the joint's z
  axis. panda_link8 is the flange; panda_hand_tcp is the tool centre point of Franka's hand
  (RotZ(-pi/4) at the flange, then 0.1034 m along z).
-->
<robot name="panda">
  <link name="panda_link0"/>
  <link name="panda_link1"/>
  <link name="panda_link2"/>
  <link name="panda_link3"/>
  <link name="panda_link4"/>
  <link name="panda_link5"/>
  <link name="panda_link6"/>
  <link name="panda_link7"/>
  <link name="panda_link8"/>
  <link name="panda_hand"/>
  <link name="panda_hand_tcp"/>

  <joint name="panda_joint1" type="revolute">
    <parent link="panda_link0"/>
    <child link="panda_link1"/>
    <origin xyz="0 0 0.333" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.1750" acceleration="15"/>
  </joint>
  <joint name="panda_joint2" type="revolute">
    <parent link="panda_link1"/>
    <child link="panda_link2"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.7628" upper="1.7628" effort="87" velocity="2.1750" acceleration="7.5"/>
  </joint>
  <joint name="panda_joint3" type="revolute">
    <parent link="panda_link2"/>
    <child link="panda_link3"/>
    <origin xyz="0 -0.316 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="87" velocity="2.1750" acceleration="10"/>
  </joint>
  <joint name="panda_joint4" type="revolute">
    <parent link="panda_link3"/>
    <child link="panda_link4"/>
    <origin xyz="0.0825 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.0718" upper="-0.0698" effort="87" velocity="2.1750" acceleration="12.5"/>
  </joint>
  <joint name="panda_joint5" type="revolute">
    <parent link="panda_link4"/>
    <child link="panda_link5"/>
    <origin xyz="-0.0825 0.384 0" rpy="-1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.6100" acceleration="15"/>
  </joint>
  <joint name="panda_joint6" type="revolute">
    <parent link="panda_link5"/>
    <child link="panda_link6"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.0175" upper="3.7525" effort="12" velocity="2.6100" acceleration="20"/>
  </joint>
  <joint name="panda_joint7" type="revolute">
    <parent link="panda_link6"/>
    <child link="panda_link7"/>
    <origin xyz="0.088 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8973" upper="2.8973" effort="12" velocity="2.6100" acceleration="20"/>
  </joint>
  <joint name="panda_joint8" type="fixed">
    <parent link="panda_link7"/>
    <child link="panda_link8"/>
    <origin xyz="0 0 0.107" rpy="0 0 0"/>
  </joint>
  <joint name="panda_hand_joint" type="fixed">
    <parent link="panda_link8"/>
    <child link="panda_hand"/>
    <origin xyz="0 0 0" rpy="0 0 -0.7853981633974483"/>
  </joint>
  <joint name="panda_hand_tcp_joint" type="fixed">
    <parent link="panda_hand"/>
    <child link="panda_hand_tcp"/>
    <origin xyz="0 0 0.1034" rpy="0 0 0"/>
  </joint>
</robot>
