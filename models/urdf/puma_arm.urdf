<?xml version="1.0"?>
<!-- The PUMA-560-like 3-DOF arm of shared/MODEL.md as URDF: waist, shoulder, elbow. The forearm
     is split in two links on a fixed joint, and massless plates sit on fixed joints at both
     ends, to show that fixed joints merge into their parent links. Used as
       urdf = { file = "urdf/puma_arm.urdf", base = "base_link", tip = "flange" }
     it gives exactly the arm of models/two_puma.toml. -->
<robot name="puma_arm">
  <link name="base_link"/>
  <link name="mount_plate"/>
  <joint name="mount" type="fixed">
    <parent link="base_link"/>
    <child link="mount_plate"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="column">
    <inertial>
      <origin xyz="0 0 0.5" rpy="0 0 0"/>
      <mass value="80"/>
      <inertia ixx="8" ixy="0" ixz="0" iyy="8" iyz="0" izz="0"/>
    </inertial>
  </link>
  <joint name="q1" type="continuous">
    <parent link="mount_plate"/>
    <child link="column"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>

  <link name="upper_arm">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="50"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="5" iyz="0" izz="5"/>
    </inertial>
  </link>
  <joint name="q2" type="revolute">
    <parent link="column"/>
    <child link="upper_arm"/>
    <origin xyz="0 0 1" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="10000" velocity="10"/>
  </joint>

  <link name="forearm">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="30"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="3" iyz="0" izz="3"/>
    </inertial>
  </link>
  <joint name="q3" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.14" upper="3.14" effort="10000" velocity="10"/>
  </joint>

  <link name="forearm_sleeve">
    <inertial>
      <origin xyz="0.5 0 0" rpy="0 0 0"/>
      <mass value="20"/>
      <inertia ixx="0" ixy="0" ixz="0" iyy="2" iyz="0" izz="2"/>
    </inertial>
  </link>
  <joint name="sleeve" type="fixed">
    <parent link="forearm"/>
    <child link="forearm_sleeve"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>

  <link name="flange"/>
  <joint name="tool" type="fixed">
    <parent link="forearm_sleeve"/>
    <child link="flange"/>
    <origin xyz="1 0 0" rpy="0 0 0"/>
  </joint>
</robot>
