<?xml version="1.0"?>
<!-- A one-joint pendulum for lfd-sim's tests: a 1 kg point-like bob (inertia 0.01 kg·m² about
     its centre) 0.5 m below a y-axis pivot. -->
<robot name="pendulum">
  <link name="base"/>
  <link name="bob">
    <inertial>
      <origin xyz="0 0 -0.5" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <joint name="pivot" type="revolute">
    <parent link="base"/>
    <child link="bob"/>
    <axis xyz="0 1 0"/>
    <limit effort="20" lower="-3" upper="3" velocity="10"/>
  </joint>
</robot>
