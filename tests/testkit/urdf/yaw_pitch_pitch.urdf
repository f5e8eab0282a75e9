<?xml version="1.0"?>
<!-- A synthetic three-joint arm for lfd-loop's tests: a continuous base yaw (no position
     limits), then a shoulder and an elbow pitching about y, a tip frame at the forearm's end;
     efforts 30, 40 and 15 N·m. -->
<robot name="yaw_pitch_pitch">
  <link name="base"/>
  <link name="turret">
    <inertial><origin xyz="0 0 0.05"/><mass value="2.0"/>
      <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="upper">
    <inertial><origin xyz="0 0 0.2"/><mass value="3.0"/>
      <inertia ixx="0.04" iyy="0.04" izz="0.003" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="fore">
    <inertial><origin xyz="0 0 0.15"/><mass value="1.5"/>
      <inertia ixx="0.012" iyy="0.012" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="tip"/>
  <joint name="yaw" type="continuous">
    <parent link="base"/><child link="turret"/><axis xyz="0 0 1"/>
    <limit effort="30.0" velocity="2.0"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="turret"/><child link="upper"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="40.0" velocity="2.0"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="fore"/><origin xyz="0 0 0.4"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="15.0" velocity="3.0"/>
  </joint>
  <joint name="tip_fixed" type="fixed">
    <parent link="fore"/><child link="tip"/><origin xyz="0 0 0.3"/>
  </joint>
</robot>
