<?xml version="1.0"?>
<!--
  The screw-driven vertical module of MIT-MANUS (000 eq. (4), Fig. 2): a rotary
  motor turns a Rollnut screw whose nut lifts the handle 19 mm per motor turn
  over 0.36 m of travel. The screw lead is declared in vertical.yaml
  (robot.screw_module.lead); the <mimic> below repeats it as a ratio
  (0.019 m / 2π rad) and the loader checks that the two agree.

  000 gives the apparent inertia at the nut (about 5.5 kg) and the module's
  total mass (7.7 kg), not their split: the carriage mass 3.5 kg (what gravity
  pulls on) and the rotor + screw inertia 1.8288e-5 kg·m² (2.0 kg reflected
  through the screw) are assumptions that reproduce the 5.5 kg.
  Motor torque 0.5 N·m continuous (≈165 N at the nut) is assumed as well.
-->
<robot name="manus_vertical_module">
  <link name="module_frame"/>

  <joint name="motor" type="continuous">
    <parent link="module_frame"/>
    <child link="rotor"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="0.5" velocity="300.0"/>
  </joint>
  <link name="rotor">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.0"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="1.82884e-5"/>
    </inertial>
  </link>

  <joint name="lift" type="prismatic">
    <parent link="module_frame"/>
    <child link="carriage"/>
    <origin xyz="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.0" upper="0.36" effort="165.0" velocity="0.9"/>
    <mimic joint="motor" multiplier="0.0030239439" offset="0"/>
  </joint>
  <link name="carriage">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
</robot>
