<?xml version="1.0"?>
<!-- A small spatial arm for the velocity-map tests: three revolute joints (yaw, pitch, pitch)
     with full, off-axis inertias and effort limits, end-effector frame "tip". Task space: the
     3-D tip position (m = 3 = n). Not a real robot. -->
<robot name="spatial3">
  <link name="base"/>
  <joint name="yaw" type="revolute">
    <parent link="base"/><child link="turret"/>
    <origin xyz="0 0 0.15" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="60" velocity="3.0"/>
  </joint>
  <link name="turret">
    <inertial><origin xyz="0.01 0 0.05" rpy="0 0 0"/><mass value="2.0"/>
      <inertia ixx="0.012" ixy="0.0004" ixz="0.0002" iyy="0.011" iyz="0" izz="0.009"/></inertial>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="turret"/><child link="upper_arm"/>
    <origin xyz="0 0.05 0.1" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.2" upper="2.2" effort="45" velocity="3.0"/>
  </joint>
  <link name="upper_arm">
    <inertial><origin xyz="0.2 0.01 0.02" rpy="0 0.1 0"/><mass value="2.4"/>
      <inertia ixx="0.004" ixy="0.0006" ixz="0.001" iyy="0.034" iyz="0.0003" izz="0.033"/></inertial>
  </link>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/><child link="forearm"/>
    <origin xyz="0.45 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2.6" upper="2.6" effort="18" velocity="4.0"/>
  </joint>
  <link name="forearm">
    <inertial><origin xyz="0.17 -0.01 0.0" rpy="0 0 0"/><mass value="1.1"/>
      <inertia ixx="0.0015" ixy="0.0002" ixz="0" iyy="0.012" iyz="0.0001" izz="0.0115"/></inertial>
  </link>
  <joint name="tip_joint" type="fixed">
    <parent link="forearm"/><child link="tip"/>
    <origin xyz="0.35 0 0.02" rpy="0 0 0"/>
  </joint>
  <link name="tip">
    <inertial><origin xyz="0 0 0" rpy="0 0 0"/><mass value="0.3"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/></inertial>
  </link>
</robot>
