<?xml version="1.0"?>
<!--
  KUKA LBR iiwa 7 R800 (7 DOF), for the taskframe project. Loaded by taskframe-robot-model
  (base `lbr_link_0`, tip `lbr_link_ee`, the flange: 35 mm above the A7 frame).

  Source of the kinematics, masses, centres of mass, inertia tensors and the joint
  position and velocity limits: lbr-stack, repository lbr-stack/lbr_fri_ros2_stack
  (Apache-2.0), package lbr_description:
    urdf/iiwa7/iiwa7_description.xacro (commit 3a770856834ef109795d890657b26f60763a55ec),
    urdf/iiwa7/joint_limits.yaml (commit 122a16a3d5e09fe673508066f332e584a10ce1e4).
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
<robot name="lbr_iiwa7">
  <link name="lbr_link_0">
    <inertial>
      <origin xyz="-0.012857 0 0.069964" rpy="0 0 0"/>
      <mass value="4.855658"/>
      <inertia ixx="0.017839" ixy="0" ixz="0.000781" iyy="0.022294" iyz="0" izz="0.021334"/>
    </inertial>
  </link>
  <joint name="lbr_A1" type="revolute">
    <parent link="lbr_link_0"/>
    <child link="lbr_link_1"/>
    <origin xyz="0 0 0.1475" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +-170 deg, 98 deg/s (lbr-stack); 176 N m (data sheet, see above) -->
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="176" velocity="1.710422666954443"/>
  </joint>
  <link name="lbr_link_1">
    <inertial>
      <origin xyz="0 -0.034819 0.123299" rpy="0 0 0"/>
      <mass value="3.394011"/>
      <inertia ixx="0.021383" ixy="0" ixz="0" iyy="0.020403" iyz="0.003797" izz="0.007563"/>
    </inertial>
  </link>
  <joint name="lbr_A2" type="revolute">
    <parent link="lbr_link_1"/>
    <child link="lbr_link_2"/>
    <origin xyz="0 -0.0105 0.1925" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <!-- +-120 deg, 98 deg/s (lbr-stack); 176 N m (data sheet, see above) -->
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="176" velocity="1.710422666954443"/>
  </joint>
  <link name="lbr_link_2">
    <inertial>
      <origin xyz="0 0.039793 0.086944" rpy="0 0 0"/>
      <mass value="4.031991"/>
      <inertia ixx="0.031697" ixy="0" ixz="0" iyy="0.03008" iyz="0.005889" izz="0.009666"/>
    </inertial>
  </link>
  <joint name="lbr_A3" type="revolute">
    <parent link="lbr_link_2"/>
    <child link="lbr_link_3"/>
    <origin xyz="0 0.0105 0.2075" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +-170 deg, 100 deg/s (lbr-stack); 110 N m (data sheet, see above) -->
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="110" velocity="1.7453292519943295"/>
  </joint>
  <link name="lbr_link_3">
    <inertial>
      <origin xyz="0 0.034819 0.123299" rpy="0 0 0"/>
      <mass value="3.394011"/>
      <inertia ixx="0.021383" ixy="0" ixz="0" iyy="0.020403" iyz="-0.003797" izz="0.007563"/>
    </inertial>
  </link>
  <joint name="lbr_A4" type="revolute">
    <parent link="lbr_link_3"/>
    <child link="lbr_link_4"/>
    <origin xyz="0 0.0105 0.1925" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <!-- +-120 deg, 130 deg/s (lbr-stack); 110 N m (data sheet, see above) -->
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="110" velocity="2.2689280275926285"/>
  </joint>
  <link name="lbr_link_4">
    <inertial>
      <origin xyz="0 -0.039793 0.086944" rpy="0 0 0"/>
      <mass value="4.031989"/>
      <inertia ixx="0.031695" ixy="0" ixz="0" iyy="0.030079" iyz="-0.005889" izz="0.009665"/>
    </inertial>
  </link>
  <joint name="lbr_A5" type="revolute">
    <parent link="lbr_link_4"/>
    <child link="lbr_link_5"/>
    <origin xyz="0 -0.0105 0.2075" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +-170 deg, 140 deg/s (lbr-stack); 110 N m (data sheet, see above) -->
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="110" velocity="2.443460952792061"/>
  </joint>
  <link name="lbr_link_5">
    <inertial>
      <origin xyz="0 -0.029824 0.076267" rpy="0 0 0"/>
      <mass value="1.529239"/>
      <inertia ixx="0.008485" ixy="0" ixz="0" iyy="0.007136" iyz="0.002806" izz="0.003848"/>
    </inertial>
  </link>
  <joint name="lbr_A6" type="revolute">
    <parent link="lbr_link_5"/>
    <child link="lbr_link_6"/>
    <origin xyz="0 -0.0707 0.1925" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <!-- +-120 deg, 180 deg/s (lbr-stack); 40 N m (data sheet, see above) -->
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="40" velocity="3.141592653589793"/>
  </joint>
  <link name="lbr_link_6">
    <inertial>
      <origin xyz="0 0.07102 0.00495" rpy="0 0 0"/>
      <mass value="2.403626"/>
      <inertia ixx="0.007067" ixy="0" ixz="0" iyy="0.006804" iyz="0.000311" izz="0.004629"/>
    </inertial>
  </link>
  <joint name="lbr_A7" type="revolute">
    <parent link="lbr_link_6"/>
    <child link="lbr_link_7"/>
    <origin xyz="0 0.0707 0.091" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <!-- +-175 deg, 180 deg/s (lbr-stack); 40 N m (data sheet, see above) -->
    <limit lower="-3.0543261909900763" upper="3.0543261909900763" effort="40" velocity="3.141592653589793"/>
  </joint>
  <link name="lbr_link_7">
    <inertial>
      <origin xyz="3.0e-06 -2.0e-06 0.013782" rpy="0 0 0"/>
      <mass value="0.259474"/>
      <inertia ixx="0.000171" ixy="0" ixz="0" iyy="0.000171" iyz="0" izz="0.000299"/>
    </inertial>
  </link>
  <joint name="lbr_joint_ee" type="fixed">
    <parent link="lbr_link_7"/>
    <child link="lbr_link_ee"/>
    <origin xyz="0 0 0.035" rpy="0 0 0"/>
  </joint>
  <link name="lbr_link_ee"/>
</robot>
