<?xml version="1.0"?>
<!--
  KUKA LBR Med 14 R820 (7 DOF), for the taskframe project. Loaded by taskframe-robot-model
  (base `lbr_link_0`, tip `lbr_link_ee`, the flange: 35 mm above the A7 frame).

  Source of the kinematics, masses, centres of mass, inertia tensors and the joint
  position and velocity limits: lbr-stack, repository lbr-stack/lbr_fri_ros2_stack
  (Apache-2.0), package lbr_description:
    urdf/med14/med14_description.xacro (commit 57865676d241c82550a1100894a8610c1b877671),
    urdf/med14/joint_limits.yaml (commit 122a16a3d5e09fe673508066f332e584a10ce1e4).
  There the model is "extracted via fusion2urdf" (CAD-derived values, not an
  identification). Values are copied as given; the xacro macro is expanded by hand
  with robot_name = "lbr" (links lbr_link_0..7, joints lbr_A1..A7, fixed joint
  lbr_joint_ee to lbr_link_ee). Limits in the yaml are in degrees and deg/s, converted
  here with pi/180.
  Not taken from lbr-stack:
  - effort limits: lbr-stack gives 200 N m for every joint (a placeholder). Used here are
    the maximum torques commonly quoted for the iiwa 14 R820 / Med 14 R820 data sheet,
    320, 320, 176, 176, 110, 40, 40 N m (A1..A7); NOT verified here against the KUKA
    document itself.
  - the joint <dynamics damping="10" friction="0.1"> of lbr-stack (a Gazebo setting) is left
    out: taskframe-robot-model has no joint friction; sim-lwr has its own friction parameters.
  - visual and collision meshes (not used).
-->
<robot name="lbr_med14">
  <link name="lbr_link_0">
    <inertial>
      <origin xyz="-0.001864 0 0.077517" rpy="0 0 0"/>
      <mass value="8.146413"/>
      <inertia ixx="0.044604" ixy="0" ixz="-0.000788" iyy="0.045465" iyz="0" izz="0.061904"/>
    </inertial>
  </link>
  <joint name="lbr_A1" type="revolute">
    <parent link="lbr_link_0"/>
    <child link="lbr_link_1"/>
    <origin xyz="0 0 0.147" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +-170 deg, 85 deg/s (lbr-stack); 320 N m (data sheet, see above) -->
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="320" velocity="1.4835298641951802"/>
  </joint>
  <link name="lbr_link_1">
    <inertial>
      <origin xyz="0 -0.033795 0.132404" rpy="0 0 0"/>
      <mass value="5.591419"/>
      <inertia ixx="0.044885" ixy="0" ixz="0" iyy="0.045283" iyz="0.006703" izz="0.016776"/>
    </inertial>
  </link>
  <joint name="lbr_A2" type="revolute">
    <parent link="lbr_link_1"/>
    <child link="lbr_link_2"/>
    <origin xyz="0 -0.01 0.2125" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <!-- +-120 deg, 85 deg/s (lbr-stack); 320 N m (data sheet, see above) -->
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="320" velocity="1.4835298641951802"/>
  </joint>
  <link name="lbr_link_2">
    <inertial>
      <origin xyz="0.000136 0.047546 0.076324" rpy="0 0 0"/>
      <mass value="6.013411"/>
      <inertia ixx="0.05833" ixy="-3.5e-05" ixz="5.9e-05" iyy="0.057062" iyz="0.010605" izz="0.017466"/>
    </inertial>
  </link>
  <joint name="lbr_A3" type="revolute">
    <parent link="lbr_link_2"/>
    <child link="lbr_link_3"/>
    <origin xyz="0 0.01 0.228" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +-170 deg, 100 deg/s (lbr-stack); 176 N m (data sheet, see above) -->
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="176" velocity="1.7453292519943295"/>
  </joint>
  <link name="lbr_link_3">
    <inertial>
      <origin xyz="0 0.034913 0.123108" rpy="0 0 0"/>
      <mass value="3.65879"/>
      <inertia ixx="0.02296" ixy="0" ixz="0" iyy="0.021913" iyz="-0.004065" izz="0.00814"/>
    </inertial>
  </link>
  <joint name="lbr_A4" type="revolute">
    <parent link="lbr_link_3"/>
    <child link="lbr_link_4"/>
    <origin xyz="0 0.0105 0.192" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <!-- +-120 deg, 75 deg/s (lbr-stack); 176 N m (data sheet, see above) -->
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="176" velocity="1.3089969389957472"/>
  </joint>
  <link name="lbr_link_4">
    <inertial>
      <origin xyz="0 -0.039793 0.086944" rpy="0 0 0"/>
      <mass value="4.358267"/>
      <inertia ixx="0.034255" ixy="0" ixz="0" iyy="0.032512" iyz="-0.006365" izz="0.010444"/>
    </inertial>
  </link>
  <joint name="lbr_A5" type="revolute">
    <parent link="lbr_link_4"/>
    <child link="lbr_link_5"/>
    <origin xyz="0 -0.0105 0.2075" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +-170 deg, 130 deg/s (lbr-stack); 110 N m (data sheet, see above) -->
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="110" velocity="2.2689280275926285"/>
  </joint>
  <link name="lbr_link_5">
    <inertial>
      <origin xyz="0 -0.029824 0.076267" rpy="0 0 0"/>
      <mass value="1.653015"/>
      <inertia ixx="0.009172" ixy="0" ixz="0" iyy="0.007714" iyz="0.003033" izz="0.004159"/>
    </inertial>
  </link>
  <joint name="lbr_A6" type="revolute">
    <parent link="lbr_link_5"/>
    <child link="lbr_link_6"/>
    <origin xyz="0 -0.0707 0.1925" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <!-- +-120 deg, 135 deg/s (lbr-stack); 40 N m (data sheet, see above) -->
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="40" velocity="2.356194490192345"/>
  </joint>
  <link name="lbr_link_6">
    <inertial>
      <origin xyz="-1.0e-06 0.07102 0.004953" rpy="0 0 0"/>
      <mass value="2.598211"/>
      <inertia ixx="0.00764" ixy="0" ixz="0" iyy="0.007355" iyz="0.000336" izz="0.005004"/>
    </inertial>
  </link>
  <joint name="lbr_A7" type="revolute">
    <parent link="lbr_link_6"/>
    <child link="lbr_link_7"/>
    <origin xyz="0 0.0707 0.091" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +-175 deg, 135 deg/s (lbr-stack); 40 N m (data sheet, see above) -->
    <limit lower="-3.0543261909900763" upper="3.0543261909900763" effort="40" velocity="2.356194490192345"/>
  </joint>
  <link name="lbr_link_7">
    <inertial>
      <origin xyz="3.0e-06 -2.0e-06 0.013782" rpy="0 0 0"/>
      <mass value="0.280474"/>
      <inertia ixx="0.000185" ixy="0" ixz="0" iyy="0.000185" iyz="0" izz="0.000323"/>
    </inertial>
  </link>
  <joint name="lbr_joint_ee" type="fixed">
    <parent link="lbr_link_7"/>
    <child link="lbr_link_ee"/>
    <origin xyz="0 0 0.035" rpy="0 0 0"/>
  </joint>
  <link name="lbr_link_ee"/>
</robot>
