<?xml version="1.0"?>
<!--
  CBM-Motus: a Cartesian belt-driven planar robot (004 eq. (1)-(6)). Two
  modules (motor, six pulleys of radius 25 mm, two belts each) move the bars of
  a double prismatic joint: x = d1, y = d2.

  004 gives the end-effector mass m_l + I_m1/R² = 2.59 kg per axis, not the
  split: the translating masses here (2.0 kg) and the shaft inertias in
  motus.yaml (I_m + 6 I_p = 3.6875e-4 kg·m², 0.59 kg reflected) are ours.
  Effort = rated motor torque / R = 2 N·m / 0.025 m = 80 N (peak 200 N in
  motus.yaml); travel ±0.275 m, the 550 mm square workspace.
-->
<robot name="cbm_motus">
  <link name="frame"/>

  <joint name="d1" type="prismatic">
    <parent link="frame"/>
    <child link="x_module"/>
    <origin xyz="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.275" upper="0.275" effort="80.0" velocity="2.0"/>
  </joint>
  <link name="x_module">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>

  <joint name="d2" type="prismatic">
    <parent link="frame"/>
    <child link="y_module"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.275" upper="0.275" effort="80.0" velocity="2.0"/>
  </joint>
  <link name="y_module">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
</robot>
