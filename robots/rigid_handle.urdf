<?xml version="1.0"?>
<!--
  The 6-D test body of backdrive (include/backdrive/robots/rigid_handle.hpp): a
  free rigid handle, held at its centre of mass, on which the full-pose form of
  the minimal-intervention controller (002 eq. 6-12, 15-16) is exercised.
  None of the three robots has orientation axes; this body stands in for the
  end effector of one that has (a 6-DOF haptic handle's reflected inertia:
  2 kg, 0.02 / 0.02 / 0.01 kg·m², our assumption). The link frame is the
  body's principal axes at its centre of mass.
-->
<robot name="rigid_handle">
  <link name="world"/>
  <joint name="free" type="floating">
    <parent link="world"/>
    <child link="handle"/>
    <origin xyz="0 0 0"/>
  </joint>
  <link name="handle">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="2.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/>
    </inertial>
  </link>
</robot>
