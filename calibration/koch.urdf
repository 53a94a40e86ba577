<?xml version="1.0" encoding="utf-8"?>
<!--
  The Koch v1.1 follower arm (Alexander Koch's low-cost arm as refined by Jess Moss): links
  with their masses, joints, origins, axes and limits. No meshes.

  The numbers are those of mani_skill/assets/robots/koch/follower_arm_v1.1_simplified.urdf in
  https://github.com/haosulab/ManiSkill (the version at commit
  1da3eebfa8c0192c2ac659841ec8096c7cdf5eee), the links' <inertial> elements included (centre
  of mass in the link's frame, mass in kg, inertia tensor in kg m^2). The design repository
  https://github.com/jess-moss/koch-v1-1 publishes CAD and meshes but no URDF, so these are
  the nearest published masses. They are kept as published, one oddity included: link_6's
  centre of mass lies 0.22 m along its y axis, far outside the wrist it belongs to (an export
  slip, by the look of it); it gives the wrist joints a few hundredths of a N m more to hold
  than the real part would. ManiSkill made the file from the design's assets with joint
  limits and axes fixed "to reflect real world behavior"; both repositories are under the
  Apache License 2.0. The joints are
  renamed to LeRobot's motor names (ManiSkill's joint_1 .. joint_6 are shoulder_pan,
  shoulder_lift, elbow_flex, wrist_flex, wrist_roll, gripper); the links keep their names but
  one: the moving jaw, ManiSkill's link "gripper", is gripper_jaw here, apart from the joint.

  Frames are that URDF's: base_link is the base, z up; the arm reaches along -y. The joint
  zeros are that URDF's too (shoulder_lift, elbow_flex at one end of their range), not the
  zero of a LeRobot calibration: calibrate your arm (servokin calibrate) before moving it.
  gripper_tcp, fixed to the wrist, is the point between the jaws.
-->
<robot name="koch">
  <link name="base_link">
    <inertial>
      <origin xyz="-0.011141 -0.10061 0.076043" rpy="0 0 0"/>
      <mass value="0.024929"/>
      <inertia ixx="1.0987E-05" ixy="-1.4265E-07" ixz="-2.3161E-06" iyy="4.9192E-05" iyz="-1.8015E-07" izz="3.8411E-05"/>
    </inertial>
  </link>
  <link name="link_1">
    <inertial>
      <origin xyz="0.00546148702076507 0.10467880012529 -0.0820307590787204" rpy="0 0 0"/>
      <mass value="0.0421762252650754"/>
      <inertia ixx="1.09781766802375E-05" ixy="4.40820563321132E-09" ixz="5.24547826280305E-09" iyy="6.35571344051651E-06" iyz="-2.55439306832928E-07" izz="9.91180823538587E-06"/>
    </inertial>
  </link>
  <link name="link_2">
    <inertial>
      <origin xyz="-0.000599521251599892 -0.01214448812913 -0.0162228482755552" rpy="0 0 0"/>
      <mass value="0.0490602741822512"/>
      <inertia ixx="1.23060578065707E-05" ixy="2.48969011965324E-07" ixz="-5.07587890385691E-09" iyy="7.57948440389379E-06" iyz="2.79698372869455E-08" izz="1.44673534182408E-05"/>
    </inertial>
  </link>
  <link name="link_3">
    <inertial>
      <origin xyz="0.000421340473778738 0.00663235728724902 0.0711027578821964" rpy="0 0 0"/>
      <mass value="0.0495780944252854"/>
      <inertia ixx="3.37548285934918E-05" ixy="-2.64464028650966E-09" ixz="1.18369553327327E-10" iyy="3.70078130346226E-05" iyz="2.89589344417314E-06" izz="8.227755425135E-06"/>
    </inertial>
  </link>
  <link name="link_4">
    <inertial>
      <origin xyz="-0.000473888588224017 -0.0549425500579234 0.00286748944029759" rpy="0 0 0"/>
      <mass value="0.0631912511759639"/>
      <inertia ixx="2.22133857277613E-05" ixy="-2.60725068002433E-09" ixz="-9.83232693502075E-11" iyy="7.3328440154108E-06" iyz="1.89503580542288E-07" izz="2.44964228707391E-05"/>
    </inertial>
  </link>
  <link name="link_5">
    <inertial>
      <origin xyz="0.00504501747147962 -9.06142822537648E-06 -0.0325201529652048" rpy="0 0 0"/>
      <mass value="0.0198049389956388"/>
      <inertia ixx="1.07826423329981E-06" ixy="1.37634813783634E-09" ixz="2.83021319815508E-08" iyy="2.87586796432686E-06" iyz="-1.33100790895479E-10" izz="2.95769278459524E-06"/>
    </inertial>
  </link>
  <link name="link_6">
    <inertial>
      <origin xyz="0.0083776132652086 0.221509253380248 -0.000322123870656721" rpy="0 0 0"/>
      <mass value="0.0286782121965461"/>
      <inertia ixx="6.8235194033342E-06" ixy="-2.84299175040268E-09" ixz="1.06006884589027E-06" iyy="8.09477227096767E-06" iyz="4.61842210237313E-08" izz="3.58058771769467E-06"/>
    </inertial>
  </link>
  <link name="gripper_jaw">
    <inertial>
      <origin xyz="0.0010818 0.032382 -0.019069" rpy="0 0 0"/>
      <mass value="0.012831"/>
      <inertia ixx="3.449E-06" ixy="-3.8704E-09" ixz="3.156E-07" iyy="2.4565E-06" iyz="3.4089E-08" izz="1.5159E-06"/>
    </inertial>
  </link>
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
