<?xml version="1.0"?>
<!-- Written for servokin's tests: a 6-DOF arm with shoulder and wrist offsets (no two wrist
     axes meet, as on the UR arms), every joint from -pi to pi but the elbow, and a tool
     frame fixed past the last link. Made-up numbers, metres. -->
<robot name="six_offset">
  <link name="base"/><link name="l1"/><link name="l2"/><link name="l3"/><link name="l4"/>
  <link name="l5"/><link name="l6"/><link name="tool"/>
  <joint name="pan" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.09"/><axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="1" velocity="1"/></joint>
  <joint name="lift" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0.13 0" rpy="0 1.5707963 0"/><axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="1" velocity="1"/></joint>
  <joint name="elbow" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0 -0.12 0.42"/><axis xyz="0 1 0"/>
    <limit lower="-2.8" upper="2.8" effort="1" velocity="1"/></joint>
  <joint name="wrist1" type="revolute"><parent link="l3"/><child link="l4"/>
    <origin xyz="0 0 0.39" rpy="0 1.5707963 0"/><axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="1" velocity="1"/></joint>
  <joint name="wrist2" type="revolute"><parent link="l4"/><child link="l5"/>
    <origin xyz="0 0.093 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.14159" upper="3.14159" effort="1" velocity="1"/></joint>
  <joint name="wrist3" type="revolute"><parent link="l5"/><child link="l6"/>
    <origin xyz="0 0 0.095"/><axis xyz="0 1 0"/>
    <limit lower="-3.14159" upper="3.14159" effort="1" velocity="1"/></joint>
  <joint name="flange" type="fixed"><parent link="l6"/><child link="tool"/>
    <origin xyz="0 0.082 0" rpy="0 0 1.5707963"/></joint>
</robot>
