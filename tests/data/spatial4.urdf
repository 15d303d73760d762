<?xml version="1.0"?>
<!-- A small spatial arm for end-to-end tests: four revolute joints (yaw, pitch, pitch, roll)
     with full inertias and effort limits, end-effector frame "tool". Not a real robot. -->
<robot name="spatial4">
  <link name="base"/>
  <joint name="yaw" type="revolute">
    <parent link="base"/><child link="upper_base"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="80" velocity="2.5"/>
  </joint>
  <link name="upper_base">
    <inertial><origin xyz="0 0 0.05" rpy="0 0 0"/><mass value="3.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.015"/></inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="upper_base"/><child link="upper_arm"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="60" velocity="2.5"/>
  </joint>
  <link name="upper_arm">
    <inertial><origin xyz="0.02 0.01 0.25" rpy="0.1 0 0"/><mass value="2.5"/>
      <inertia ixx="0.055" ixy="0.001" ixz="0.002" iyy="0.054" iyz="0.0005" izz="0.004"/></inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/><child link="forearm"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" effort="30" velocity="3.0"/>
  </joint>
  <link name="forearm">
    <inertial><origin xyz="0.2 0 0.0" rpy="0 0 0"/><mass value="1.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.021" iyz="0" izz="0.021"/></inertial>
  </link>
  <joint name="wrist" type="revolute">
    <parent link="forearm"/><child link="hand"/>
    <origin xyz="0.4 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3.0" upper="3.0" effort="8" velocity="4.0"/>
  </joint>
  <link name="hand">
    <inertial><origin xyz="0.05 0.02 0.01" rpy="0 0 0"/><mass value="0.6"/>
      <inertia ixx="0.0008" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="tool_joint" type="fixed">
    <parent link="hand"/><child link="tool"/>
    <origin xyz="0.1 0.05 0" rpy="0 0 0"/>
  </joint>
  <link name="tool"/>
</robot>
