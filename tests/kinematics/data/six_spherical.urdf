<?xml version="1.0"?>
<!-- Written for servokin's tests: a 6-DOF arm whose last three axes meet in one point (a
     spherical wrist) and whose first two meet too, so Pieper's decoupling applies; a tilted
     mounting (rpy) on two joints, narrower limits on the elbow and the wrist's middle joint,
     and a tool frame off the wrist centre. Made-up numbers, metres. -->
<robot name="six_spherical">
  <link name="base"/><link name="s1"/><link name="s2"/><link name="fore"/><link name="w1"/>
  <link name="w2"/><link name="w3"/><link name="tcp"/>
  <joint name="yaw" type="revolute"><parent link="base"/><child link="s1"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="1" velocity="1"/></joint>
  <joint name="shoulder" type="revolute"><parent link="s1"/><child link="s2"/>
    <origin xyz="0 0 0" rpy="0.05 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.9" upper="1.9" effort="1" velocity="1"/></joint>
  <joint name="elbow" type="revolute"><parent link="s2"/><child link="fore"/>
    <origin xyz="0.02 0 0.35"/><axis xyz="0 1 0"/>
    <limit lower="-2.4" upper="2.2" effort="1" velocity="1"/></joint>
  <joint name="roll1" type="revolute"><parent link="fore"/><child link="w1"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="1" velocity="1"/></joint>
  <joint name="bend" type="revolute"><parent link="w1"/><child link="w2"/>
    <origin xyz="0 0 0" rpy="0 0 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="1" velocity="1"/></joint>
  <joint name="roll2" type="revolute"><parent link="w2"/><child link="w3"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="3.0" effort="1" velocity="1"/></joint>
  <joint name="tool_mount" type="fixed"><parent link="w3"/><child link="tcp"/>
    <origin xyz="0.01 0 0.09" rpy="0 -0.2 0.4"/></joint>
</robot>
