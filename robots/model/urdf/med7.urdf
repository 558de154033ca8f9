<?xml version="1.0"?>
<!--
  KUKA LBR Med 7 R800 (7 DOF), for the taskframe project. Loaded by taskframe-robot-model
  (base `lbr_link_0`, tip `lbr_link_ee`, the flange: 35 mm above the A7 frame).

  Source of the kinematics, masses, centres of mass, inertia tensors and the joint
  position and velocity limits: lbr-stack, repository lbr-stack/lbr_fri_ros2_stack
  (Apache-2.0), package lbr_description:
    urdf/med7/med7_description.xacro (commit 1a899924f5a7663ac4356f2aa74963887e12f0d8),
    urdf/med7/joint_limits.yaml (commit 31d3999ef1680e6861219cffa45537292e37fb09).
  There the model is "extracted via fusion2urdf" (CAD-derived values, not an
  identification). Values are copied as given; the xacro macro is expanded by hand
  with robot_name = "lbr" (links lbr_link_0..7, joints lbr_A1..A7, fixed joint
  lbr_joint_ee to lbr_link_ee). Limits in the yaml are in degrees and deg/s, converted
  here with pi/180.
  Not taken from lbr-stack:
  - effort limits: lbr-stack gives 200 N m for every joint (a placeholder). Used here are
    the maximum torques commonly quoted for the iiwa 7 R800 / Med 7 R800 data sheet,
    176, 176, 110, 110, 110, 40, 40 N m (A1..A7); NOT verified here against the KUKA
    document itself.
  - the joint <dynamics damping="10" friction="0.1"> of lbr-stack (a Gazebo setting) is left
    out: taskframe-robot-model has no joint friction; sim-lwr has its own friction parameters.
  - visual and collision meshes (not used).
-->
<robot name="lbr_med7">
  <link name="lbr_link_0">
    <inertial>
      <origin xyz="-0.001896 0 0.076263" rpy="0 0 0"/>
      <mass value="7.143112"/>
      <inertia ixx="0.038694" ixy="0" ixz="-0.000686" iyy="0.039461" iyz="0" izz="0.054387"/>
    </inertial>
  </link>
  <joint name="lbr_A1" type="revolute">
    <parent link="lbr_link_0"/>
    <child link="lbr_link_1"/>
    <origin xyz="0 0 0.1475" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +-169 deg, 98 deg/s (lbr-stack); 176 N m (data sheet, see above) -->
    <limit lower="-2.949606435870417" upper="2.949606435870417" effort="176" velocity="1.710422666954443"/>
  </joint>
  <link name="lbr_link_1">
    <inertial>
      <origin xyz="0 -0.034819 0.123299" rpy="0 0 0"/>
      <mass value="3.271499"/>
      <inertia ixx="0.020611" ixy="0" ixz="0" iyy="0.019667" iyz="0.00366" izz="0.00729"/>
    </inertial>
  </link>
  <joint name="lbr_A2" type="revolute">
    <parent link="lbr_link_1"/>
    <child link="lbr_link_2"/>
    <origin xyz="0 -0.0105 0.1925" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <!-- +-119 deg, 98 deg/s (lbr-stack); 176 N m (data sheet, see above) -->
    <limit lower="-2.076941809873252" upper="2.076941809873252" effort="176" velocity="1.710422666954443"/>
  </joint>
  <link name="lbr_link_2">
    <inertial>
      <origin xyz="0 0.039793 0.086944" rpy="0 0 0"/>
      <mass value="3.886413"/>
      <inertia ixx="0.030552" ixy="0" ixz="0" iyy="0.028995" iyz="0.005676" izz="0.009317"/>
    </inertial>
  </link>
  <joint name="lbr_A3" type="revolute">
    <parent link="lbr_link_2"/>
    <child link="lbr_link_3"/>
    <origin xyz="0 0.0105 0.2075" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +-169 deg, 100 deg/s (lbr-stack); 110 N m (data sheet, see above) -->
    <limit lower="-2.949606435870417" upper="2.949606435870417" effort="110" velocity="1.7453292519943295"/>
  </joint>
  <link name="lbr_link_3">
    <inertial>
      <origin xyz="0 0.034819 0.123299" rpy="0 0 0"/>
      <mass value="3.271499"/>
      <inertia ixx="0.020611" ixy="0" ixz="0" iyy="0.019667" iyz="-0.00366" izz="0.00729"/>
    </inertial>
  </link>
  <joint name="lbr_A4" type="revolute">
    <parent link="lbr_link_3"/>
    <child link="lbr_link_4"/>
    <origin xyz="0 0.0105 0.1925" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <!-- +-119 deg, 130 deg/s (lbr-stack); 110 N m (data sheet, see above) -->
    <limit lower="-2.076941809873252" upper="2.076941809873252" effort="110" velocity="2.2689280275926285"/>
  </joint>
  <link name="lbr_link_4">
    <inertial>
      <origin xyz="0 -0.039793 0.086944" rpy="0 0 0"/>
      <mass value="3.886411"/>
      <inertia ixx="0.030547" ixy="0" ixz="0" iyy="0.028993" iyz="-0.005676" izz="0.009313"/>
    </inertial>
  </link>
  <joint name="lbr_A5" type="revolute">
    <parent link="lbr_link_4"/>
    <child link="lbr_link_5"/>
    <origin xyz="0 -0.0105 0.2075" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +-169 deg, 140 deg/s (lbr-stack); 110 N m (data sheet, see above) -->
    <limit lower="-2.949606435870417" upper="2.949606435870417" effort="110" velocity="2.443460952792061"/>
  </joint>
  <link name="lbr_link_5">
    <inertial>
      <origin xyz="0 -0.029824 0.076267" rpy="0 0 0"/>
      <mass value="1.474048"/>
      <inertia ixx="0.008179" ixy="0" ixz="0" iyy="0.006879" iyz="0.002704" izz="0.003709"/>
    </inertial>
  </link>
  <joint name="lbr_A6" type="revolute">
    <parent link="lbr_link_5"/>
    <child link="lbr_link_6"/>
    <origin xyz="0 -0.0707 0.1925" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <!-- +-119 deg, 180 deg/s (lbr-stack); 40 N m (data sheet, see above) -->
    <limit lower="-2.076941809873252" upper="2.076941809873252" effort="40" velocity="3.141592653589793"/>
  </joint>
  <link name="lbr_link_6">
    <inertial>
      <origin xyz="-1.0e-06 0.07102 0.004953" rpy="0 0 0"/>
      <mass value="2.316911"/>
      <inertia ixx="0.006813" ixy="0" ixz="0" iyy="0.006559" iyz="0.0003" izz="0.004462"/>
    </inertial>
  </link>
  <joint name="lbr_A7" type="revolute">
    <parent link="lbr_link_6"/>
    <child link="lbr_link_7"/>
    <origin xyz="0 0.0707 0.091" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +-174 deg, 180 deg/s (lbr-stack); 40 N m (data sheet, see above) -->
    <limit lower="-3.036872898470133" upper="3.036872898470133" effort="40" velocity="3.141592653589793"/>
  </joint>
  <link name="lbr_link_7">
    <inertial>
      <origin xyz="3.0e-06 -2.0e-06 0.013782" rpy="0 0 0"/>
      <mass value="0.250108"/>
      <inertia ixx="0.000165" ixy="0" ixz="0" iyy="0.000165" iyz="0" izz="0.000288"/>
    </inertial>
  </link>
  <joint name="lbr_joint_ee" type="fixed">
    <parent link="lbr_link_7"/>
    <child link="lbr_link_ee"/>
    <origin xyz="0 0 0.035" rpy="0 0 0"/>
  </joint>
  <link name="lbr_link_ee"/>
</robot>
