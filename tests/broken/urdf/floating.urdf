<?xml version="1.0"?>
<robot name="floating">
  <link name="world"/>
  <link name="base_link">
    <inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="30"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="2" iyz="0" izz="2"/></inertial>
  </link>
  <link name="base_footprint">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.0001"/>
      <inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>
  </link>
  <link name="link1">
    <inertial><origin xyz="0.1 0 0" rpy="0 0 0"/><mass value="2"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
  </link>
  <joint name="root_joint" type="floating"><parent link="world"/><child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/></joint>
  <joint name="footprint_joint" type="fixed"><parent link="base_link"/><child link="base_footprint"/>
    <origin xyz="0 0 -0.2" rpy="0 0 0"/></joint>
  <joint name="joint1" type="revolute"><parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>
