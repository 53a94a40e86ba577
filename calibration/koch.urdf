<?xml version="1.0" encoding="utf-8"?>
<!--
  The Koch v1.1 follower arm (Alexander Koch's low-cost arm as refined by Jess Moss), kinematics
  only: links, joints, origins, axes and limits. No meshes, no inertials.

  The numbers are those of mani_skill/assets/robots/koch/follower_arm_v1.1_simplified.urdf in
  https://github.com/haosulab/ManiSkill (the version at commit 1da3eeb), which ManiSkill made
  from the design's assets in https://github.com/jess-moss/koch-v1-1 with joint limits and axes
  fixed "to reflect real world behavior"; both are under the Apache License 2.0. The joints are
  renamed to LeRobot's motor names (ManiSkill's joint_1 .. joint_6 are shoulder_pan,
  shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper); the links keep their names but
  one: the moving jaw, ManiSkill's link "gripper", is gripper_jaw here, apart from the joint.

  Frames are that URDF's: base_link is the base, z up; the arm reaches along -y. The joint
  zeros are that URDF's too (shoulder_lift, elbow_flex at one end of their range), not the
  zero of a LeRobot calibration: calibrate your arm (servokin calibrate) before moving it.
  gripper_tcp, fixed to the wrist, is the point between the jaws.
-->
<robot name="koch">
  <link name="base_link"/>
  <link name="link_1"/>
  <link name="link_2"/>
  <link name="link_3"/>
  <link name="link_4"/>
  <link name="link_5"/>
  <link name="link_6"/>
  <link name="gripper_jaw"/>
  <link name="gripper_tcp"/>

  <!-- the first servo's mount on the base -->
  <joint name="fixed_joint" type="fixed">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0.0005 -0.056 0.021" rpy="0 0 0"/>
  </joint>

  <!-- ManiSkill's joint_1: base yaw (XL430-W250, id 1) -->
  <joint name="shoulder_pan" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0 -0.011858 0.020066" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.14159" upper="3.14159" effort="1" velocity="1"/>
  </joint>

  <!-- joint_2: shoulder pitch (XL430-W250, id 2) -->
  <joint name="shoulder_lift" type="revolute">
    <parent link="link_2"/>
    <child link="link_3"/>
    <origin xyz="0.020713 0 0.015368" rpy="1.5707963 0 0"/>
    <axis xyz="-1 0 0"/>
    <limit lower="0" upper="2.2" effort="1" velocity="1"/>
  </joint>

  <!-- joint_3: elbow (XL330-M288, id 3) -->
  <joint name="elbow_flex" type="revolute">
    <parent link="link_3"/>
    <child link="link_4"/>
    <origin xyz="-0.038026 -0.014951 0.108424" rpy="-1.5707963 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="3.05" effort="1" velocity="1"/>
  </joint>

  <!-- joint_4: wrist pitch (XL330-M288, id 4) -->
  <joint name="wrist_flex" type="revolute">
    <parent link="link_4"/>
    <child link="link_5"/>
    <origin xyz="-0.000251 -0.100502 0.002641" rpy="-1.5707963 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.5" upper="2.14159" effort="1" velocity="1"/>
  </joint>

  <!-- joint_5: wrist roll (XL330-M288, id 5) -->
  <joint name="wrist_roll" type="revolute">
    <parent link="link_5"/>
    <child link="link_6"/>
    <origin xyz="0.019234 0.00037 -0.044779" rpy="0 0 -1.5707963"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-3.14159" upper="3.14159" effort="1" velocity="1"/>
  </joint>

  <!-- the point between the jaws, fixed to the wrist: the arm's tip -->
  <joint name="gripper_tcp_joint" type="fixed">
    <parent link="link_6"/>
    <child link="gripper_tcp"/>
    <origin xyz="-0.008 0 -0.065" rpy="0 0 0"/>
  </joint>

  <!-- joint_6: the moving jaw (XL330-M288, id 6); it does not move gripper_tcp -->
  <joint name="gripper" type="revolute">
    <parent link="link_6"/>
    <child link="gripper_jaw"/>
    <origin xyz="0.007429 -0.017441 -0.013336" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0" upper="1.6" effort="1" velocity="1"/>
  </joint>
</robot>
