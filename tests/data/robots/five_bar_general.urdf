<?xml version="1.0"?>
<!-- Test fixture: a textbook planar five-bar, base joints 0.15 m apart, handle
     at the loop closure, masses on every link, one base joint with a yaw in
     its origin (to exercise the joint offsets). -->
<robot name="five_bar_general">
  <link name="base"/>

  <joint name="left_motor" type="revolute">
    <parent link="base"/>
    <child link="left_proximal"/>
    <origin xyz="-0.075 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="3.5" effort="10.0" velocity="10.0"/>
  </joint>
  <link name="left_proximal">
    <inertial>
      <origin xyz="0.12 0.005 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/>
    </inertial>
  </link>
  <joint name="left_elbow" type="continuous">
    <parent link="left_proximal"/>
    <child link="left_distal"/>
    <origin xyz="0.25 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="left_distal">
    <inertial>
      <origin xyz="0.17 0.01 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/>
    </inertial>
  </link>
  <joint name="left_tip_joint" type="fixed">
    <parent link="left_distal"/>
    <child link="left_tip"/>
    <origin xyz="0.35 0 0"/>
  </joint>
  <link name="left_tip">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>

  <joint name="right_motor" type="revolute">
    <parent link="base"/>
    <child link="right_proximal"/>
    <origin xyz="0.075 0 0" rpy="0 0 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0" upper="2.0" effort="10.0" velocity="10.0"/>
  </joint>
  <link name="right_proximal">
    <inertial>
      <origin xyz="0.1 -0.01 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.0035"/>
    </inertial>
  </link>
  <joint name="right_elbow" type="continuous">
    <parent link="right_proximal"/>
    <child link="right_distal"/>
    <origin xyz="0.25 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <link name="right_distal">
    <inertial>
      <origin xyz="0.15 0 0"/>
      <mass value="0.35"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.0035" iyz="0" izz="0.0035"/>
    </inertial>
  </link>
  <joint name="right_tip_joint" type="fixed">
    <parent link="right_distal"/>
    <child link="right_tip"/>
    <origin xyz="0.35 0 0"/>
  </joint>
  <link name="right_tip"/>
</robot>
