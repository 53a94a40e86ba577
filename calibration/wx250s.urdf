<?xml version="1.0" encoding="utf-8"?>
<!--
  The Trossen Robotics / Interbotix WidowX-250 6DOF arm ("wx250s"): links, joints, origins,
  axes, limits and inertials. No meshes, no collision geometry, no transmissions.

  Every number below is the manufacturer's: this is the plain-URDF expansion of
  interbotix_ros_xsarms/interbotix_xsarm_descriptions/urdf/wx250s.urdf.xacro in
  https://github.com/Interbotix/interbotix_ros_manipulators (branch main at commit 0bb2b0e,
  July 2024; the file itself unchanged since commit 5640f82, October 2020), BSD 3-Clause
  licence, with the xacro's default arguments (robot_name wx250s, base_link_frame base_link,
  show_gripper_bar and show_gripper_fingers true, show_ar_tag and use_world_frame false).
  The ROS 2 branches (humble, rolling at commit 04a3506) give the same origins, axes, limits
  and inertials. Expanded here: pi_offset = 0.00001, so waist, forearm_roll and wrist_rotate
  are limited to +-(pi - 0.00001) rad; shoulder -108..114 deg, elbow -123..92 deg,
  wrist_angle -100..123 deg (the xacro's radians(...)). Link and joint names are the
  published ones (with the default robot_name prefix), so a frame or a joint angle means the
  same here, in the xacro, in Interbotix's driver and in its MoveIt configuration.

  One change, and why: the fingers. In the xacro left_finger is a prismatic joint (0.015 ..
  0.037 m) and right_finger mimics it. On the arm no servo drives them: the gripper servo's
  horn (the continuous joint "gripper") pushes them through two links, and Interbotix's
  driver computes the finger travel from the horn angle (horn_radius 0.014 m, arm_length
  0.024 m in interbotix_xsarm_control/config/wx250s.yaml), a relation URDF's linear <mimic>
  cannot express. Here both finger joints are fixed at the published lower limit (the fingers
  closed: 30 mm apart), so that servokin's joints are the servos' joints: waist, shoulder,
  elbow, forearm_roll, wrist_angle, wrist_rotate (the arm) and gripper (a tool). Their links,
  names and inertials are kept.

  Frames are the published URDF's: wx250s/base_link is the base plate, x forward, z up; at
  all-zero joint values the arm points forward, and wx250s/ee_gripper_link (the point between
  the fingers) sits at (0.458325, 0, 0.36065), Trossen's "M" of the arm's product-of-
  exponentials model (interbotix_xsarms_docs, specifications/wx250s). Its x axis points out
  of the gripper.
-->
<robot name="wx250s">
  <link name="wx250s/base_link">
    <inertial>
      <origin rpy="0 0 1.5707963267948966" xyz="-0.0380446000 0.0006138920 0.0193354000"/>
      <mass value="0.538736"/>
      <inertia ixx="0.0021150000" iyy="0.0006921000" izz="0.0025240000" ixy="-0.0000163500" ixz="0.0000006998" iyz="0.0000464200"/>
    </inertial>
  </link>

  <!-- base yaw (XM430-W350 id 1) -->
  <joint name="waist" type="revolute">
    <axis xyz="0 0 1"/>
    <limit effort="10" lower="-3.141582653589793" upper="3.141582653589793" velocity="3.141592653589793"/>
    <origin rpy="0 0 0" xyz="0 0 0.072"/>
    <parent link="wx250s/base_link"/>
    <child link="wx250s/shoulder_link"/>
    <dynamics friction="0.1"/>
  </joint>
  <link name="wx250s/shoulder_link">
    <inertial>
      <origin rpy="0 0 1.5707963267948966" xyz="0.0000223482 0.0000414609 0.0066287000"/>
      <mass value="0.480879"/>
      <inertia ixx="0.0003790000" iyy="0.0005557000" izz="0.0005889000" ixy="0.0000000022" ixz="-0.0000003561" iyz="0.0000012245"/>
    </inertial>
  </link>

  <!-- shoulder pitch (two XM430-W350: id 2, and id 3 following it by Secondary ID) -->
  <joint name="shoulder" type="revolute">
    <axis xyz="0 1 0"/>
    <limit effort="20" lower="-1.8849555921538759" upper="1.9896753472735358" velocity="3.141592653589793"/>
    <origin rpy="0 0 0" xyz="0 0 0.03865"/>
    <parent link="wx250s/shoulder_link"/>
    <child link="wx250s/upper_arm_link"/>
    <dynamics friction="0.1"/>
  </joint>
  <link name="wx250s/upper_arm_link">
    <inertial>
      <origin rpy="0 0 1.5707963267948966" xyz="0.0171605000 0.0000002725 0.1913230000"/>
      <mass value="0.430811"/>
      <inertia ixx="0.0034630000" iyy="0.0035870000" izz="0.0004566000" ixy="-0.0000000001" ixz="-0.0000000002" iyz="0.0004272000"/>
    </inertial>
  </link>

  <!-- elbow pitch (two XM430-W350: id 4, and id 5 following it by Secondary ID) -->
  <joint name="elbow" type="revolute">
    <axis xyz="0 1 0"/>
    <limit effort="15" lower="-2.1467549799530254" upper="1.6057029118347832" velocity="3.141592653589793"/>
    <origin rpy="0 0 0" xyz="0.04975 0 0.25"/>
    <parent link="wx250s/upper_arm_link"/>
    <child link="wx250s/upper_forearm_link"/>
    <dynamics friction="0.1"/>
  </joint>
  <link name="wx250s/upper_forearm_link">
    <inertial>
      <origin rpy="0 0 0" xyz="0.1079630000 0.0001158760 0"/>
      <mass value="0.234589"/>
      <inertia ixx="0.0000397100" iyy="0.0008878000" izz="0.0008880000" ixy="0.0000023528" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <!-- forearm roll (XM430-W350 id 6) -->
  <joint name="forearm_roll" type="revolute">
    <axis xyz="1 0 0"/>
    <limit effort="2" lower="-3.141582653589793" upper="3.141582653589793" velocity="3.141592653589793"/>
    <origin rpy="0 0 0" xyz="0.175 0 0"/>
    <parent link="wx250s/upper_forearm_link"/>
    <child link="wx250s/lower_forearm_link"/>
    <dynamics friction="0.1"/>
  </joint>
  <link name="wx250s/lower_forearm_link">
    <inertial>
      <origin rpy="3.141592653589793 0 0" xyz="0.0374395000 0.0052225200 0"/>
      <mass value="0.220991"/>
      <inertia ixx="0.0000636900" iyy="0.0001677000" izz="0.0001834000" ixy="-0.0000229200" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <!-- wrist pitch (XM430-W350 id 7) -->
  <joint name="wrist_angle" type="revolute">
    <axis xyz="0 1 0"/>
    <limit effort="5" lower="-1.7453292519943295" upper="2.1467549799530254" velocity="3.141592653589793"/>
    <origin rpy="0 0 0" xyz="0.075 0 0"/>
    <parent link="wx250s/lower_forearm_link"/>
    <child link="wx250s/wrist_link"/>
    <dynamics friction="0.1"/>
  </joint>
  <link name="wx250s/wrist_link">
    <inertial>
      <origin rpy="0 0 1.5707963267948966" xyz="0.0423600000 -0.0000106630 0.0105770000"/>
      <mass value="0.084957"/>
      <inertia ixx="0.0000308200" iyy="0.0000282200" izz="0.0000315200" ixy="0.0000000191" ixz="0.0000000023" iyz="0.0000025481"/>
    </inertial>
  </link>

  <!-- wrist roll (XL430-W250 id 8) -->
  <joint name="wrist_rotate" type="revolute">
    <axis xyz="1 0 0"/>
    <limit effort="1" lower="-3.141582653589793" upper="3.141582653589793" velocity="3.141592653589793"/>
    <origin rpy="0 0 0" xyz="0.065 0 0"/>
    <parent link="wx250s/wrist_link"/>
    <child link="wx250s/gripper_link"/>
    <dynamics friction="0.1"/>
  </joint>
  <link name="wx250s/gripper_link">
    <inertial>
      <origin rpy="0 0 1.5707963267948966" xyz="0.0216310000 0.0000002516 0.0114100000"/>
      <mass value="0.072885"/>
      <inertia ixx="0.0000253700" iyy="0.0000183600" izz="0.0000167400" ixy="0.0000000000" ixz="0.0000000000" iyz="0.0000004340"/>
    </inertial>
  </link>

  <joint name="ee_arm" type="fixed">
    <origin rpy="0 0 0" xyz="0.043 0 0"/>
    <parent link="wx250s/gripper_link"/>
    <child link="wx250s/ee_arm_link"/>
  </joint>
  <link name="wx250s/ee_arm_link">
    <inertial>
      <mass value="0.001"/>
      <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <!-- the gripper servo's horn (XL430-W250 id 9): a tool joint; it does not move the tip -->
  <joint name="gripper" type="continuous">
    <axis xyz="1 0 0"/>
    <limit effort="1" velocity="3.141592653589793"/>
    <origin rpy="0 0 0" xyz="0.0055 0 0"/>
    <parent link="wx250s/ee_arm_link"/>
    <child link="wx250s/gripper_prop_link"/>
    <dynamics friction="0.1"/>
  </joint>
  <link name="wx250s/gripper_prop_link">
    <inertial>
      <origin rpy="0 0 1.5707963267948966" xyz="0.0008460000 -0.0000016817 0.0000420000"/>
      <mass value="0.00434"/>
      <inertia ixx="0.0000005923" iyy="0.0000011156" izz="0.0000005743" ixy="0.0000000000" ixz="0.0000003195" iyz="-0.0000000004"/>
    </inertial>
  </link>

  <joint name="gripper_bar" type="fixed">
    <origin rpy="0 0 0" xyz="0 0 0"/>
    <parent link="wx250s/ee_arm_link"/>
    <child link="wx250s/gripper_bar_link"/>
  </joint>
  <link name="wx250s/gripper_bar_link">
    <inertial>
      <origin rpy="0 0 1.5707963267948966" xyz="0.0096870000 0.0000008177 0.0049620000"/>
      <mass value="0.034199"/>
      <inertia ixx="0.0000074125" iyy="0.0000284300" izz="0.0000286000" ixy="-0.0000000008" ixz="-0.0000000006" iyz="-0.0000013889"/>
    </inertial>
  </link>

  <joint name="ee_bar" type="fixed">
    <origin rpy="0 0 0" xyz="0.023 0 0"/>
    <parent link="wx250s/gripper_bar_link"/>
    <child link="wx250s/fingers_link"/>
  </joint>
  <link name="wx250s/fingers_link">
    <inertial>
      <mass value="0.001"/>
      <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>

  <!-- published: prismatic along y, 0.015 .. 0.037 m; fixed here at 0.015 (see the top) -->
  <joint name="left_finger" type="fixed">
    <origin rpy="0 0 0" xyz="0 0.015 0"/>
    <parent link="wx250s/fingers_link"/>
    <child link="wx250s/left_finger_link"/>
  </joint>
  <link name="wx250s/left_finger_link">
    <inertial>
      <origin rpy="3.141592653589793 3.141592653589793 1.5707963267948966" xyz="0.0138160000 0.0000000000 0.0000000000"/>
      <mass value="0.016246"/>
      <inertia ixx="0.0000047310" iyy="0.0000015506" izz="0.0000037467" ixy="-0.0000004560" ixz="0.0000000000" iyz="0.0000000000"/>
    </inertial>
  </link>

  <!-- published: prismatic along y, -0.037 .. -0.015 m, mimicking left_finger (x -1);
       fixed here at -0.015 -->
  <joint name="right_finger" type="fixed">
    <origin rpy="0 0 0" xyz="0 -0.015 0"/>
    <parent link="wx250s/fingers_link"/>
    <child link="wx250s/right_finger_link"/>
  </joint>
  <link name="wx250s/right_finger_link">
    <inertial>
      <origin rpy="0 3.141592653589793 1.5707963267948966" xyz="0.0138160000 0.0000000000 0.0000000000"/>
      <mass value="0.016246"/>
      <inertia ixx="0.0000047310" iyy="0.0000015506" izz="0.0000037467" ixy="0.0000004560" ixz="0.0000000000" iyz="0.0000000000"/>
    </inertial>
  </link>

  <!-- between the fingers: the default tip -->
  <joint name="ee_gripper" type="fixed">
    <origin rpy="0 0 0" xyz="0.027575 0 0"/>
    <parent link="wx250s/fingers_link"/>
    <child link="wx250s/ee_gripper_link"/>
  </joint>
  <link name="wx250s/ee_gripper_link">
    <inertial>
      <mass value="0.001"/>
      <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
</robot>
