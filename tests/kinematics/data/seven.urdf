<?xml version="1.0"?>
<!-- Written for servokin's tests: a 7-DOF arm (alternating turn and bend joints with offsets
     at the elbow, as on the Panda), limits inside a turn, a hand frame fixed past the flange.
     Made-up numbers, metres. -->
<robot name="seven">
  <link name="base"/><link name="a1"/><link name="a2"/><link name="a3"/><link name="a4"/>
  <link name="a5"/><link name="a6"/><link name="a7"/><link name="hand"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a1"/>
    <origin xyz="0 0 0.33"/><axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a1"/><child link="a2"/>
    <origin xyz="0 0 0" rpy="-1.5707963 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1.7" upper="1.7" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="a2"/><child link="a3"/>
    <origin xyz="0 -0.31 0" rpy="1.5707963 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="1" velocity="1"/></joint>
  <joint name="j4" type="revolute"><parent link="a3"/><child link="a4"/>
    <origin xyz="0.08 0 0" rpy="1.5707963 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-3.0" upper="-0.07" effort="1" velocity="1"/></joint>
  <joint name="j5" type="revolute"><parent link="a4"/><child link="a5"/>
    <origin xyz="-0.08 0.38 0" rpy="-1.5707963 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="1" velocity="1"/></joint>
  <joint name="j6" type="revolute"><parent link="a5"/><child link="a6"/>
    <origin xyz="0 0 0" rpy="1.5707963 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.1" upper="3.7" effort="1" velocity="1"/></joint>
  <joint name="j7" type="revolute"><parent link="a6"/><child link="a7"/>
    <origin xyz="0.09 0 0" rpy="1.5707963 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="1" velocity="1"/></joint>
  <joint name="flange" type="fixed"><parent link="a7"/><child link="hand"/>
    <origin xyz="0 0 0.2" rpy="0 0 -0.785398"/></joint>
</robot>
