<?xml version="1.0"?>
<!-- One revolute joint j1 from base to l1: a user URDF for the configuration's error tests. -->
<robot name="r"><link name="base"/><link name="l1"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>
