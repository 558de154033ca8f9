<?xml version="1.0"?>
<!--
  KUKA LWR 4+ (7 DOF), written for the taskframe project from published parameters.
  Loaded by taskframe-robot-model (base `lwr_base_link`, tip `lwr_flange`).

  Sources:
  [A] Kinematics: KUKA's published link lengths of the LWR 4+: base plate to the A2
      axis 310.5 mm, A2 to A4 400 mm, A4 to A6 390 mm, A6 to the flange 78 mm; axes A1,
      A3, A5, A7 about z and A2, A4, A6 about y in the stretched (all-zero) pose, which
      points straight up. These are the lengths quoted for the arm (rounded to
      0.31/0.4/0.39/0.078 m) and the ones of the public model [B]; the KUKA
      specification document itself could not be opened here to check them.
      The split of each length at the roll joints (A1 102 mm above the base plate, A3
      191.5 mm above A2, A5 191.5 mm above A4) and the axis signs (A2 -y, A4 +y, A6 -y)
      follow [B]; the split does not change the pose of the A2, A4, A6 or flange
      frames.
      Joint limits: +-170, +-120, +-170, +-120, +-170, +-120, +-170 deg (KUKA).
      Effort limits 176, 176, 100, 100, 100, 38, 38 N m and velocity limits 110, 110, 128,
      128, 204, 184, 184 deg/s are the commonly quoted LWR 4+ data-sheet values;
      NOT verified here against the KUKA document itself.
  [B] Dynamics: masses, centres of mass and inertia tensors of the public LWR 4+ model
      of ISIR (Sorbonne Universite), repository kuka-isir/rtt_lwr, file
      lwr_description/urdf/lwr.urdf.xacro (CAD-derived values, not an identification).
      Deviations from [B] are marked DEVIATION below.
  Not used: the identified parameters of Jubien, Gautier & Janot 2014, "Dynamic
      identification of the Kuka LightWeight robot ..." (title as cited in the project's
      issue 6). Inverse-dynamics identification of that kind yields *base* (grouped)
      parameters, which cannot be split into per-link URDF inertias without extra
      assumptions, and the paper could not be consulted here, so none of its numbers
      is used.
  The inertial origins are the centres of mass in the link frame (rpy 0), tensors about
  the centre of mass in link axes. Total moving mass 12.4 kg (about 16 kg is the commonly
  quoted weight of the whole arm with its base; not verified here).
-->
<robot name="kuka_lwr4plus">
  <!-- [B] CAD values of link_0 (fixed to the world: no effect on the dynamics). -->
  <link name="lwr_base_link">
    <inertial>
      <origin xyz="-0.000638499331014356 5.02538509694617e-06 0.0482289968116927" rpy="0 0 0"/>
      <mass value="1.21032454350876"/>
      <inertia ixx="0.0262560565710656" ixy="-5.2754950052563e-07" ixz="3.77940202490646e-05" iyy="0.0280724642508563" iyz="-2.56972470148208e-07" izz="0.0306998250407766"/>
    </inertial>
  </link>
  <!-- [A] -->
  <joint name="lwr_a1" type="revolute">
    <parent link="lwr_base_link"/>
    <child link="lwr_link_1"/>
    <origin xyz="0 0 0.102" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="176" velocity="1.9198621771937625"/>
  </joint>
  <!-- [B] mass and centre of mass of link_1. DEVIATION: [B] gives link_1 an inertia tensor exactly 10x that of the geometrically identical link_3 (ixx 0.156 vs 0.0156, izz 0.0441 vs 0.00441), which we take to be a typo; we use link_3's tensor mirrored in y (iyz and ixy sign flipped, matching link_1's +y centre of mass). Not verified against a measurement. -->
  <link name="lwr_link_1">
    <inertial>
      <origin xyz="-6.33965437334127e-08 0.0233273473346096 0.118146290406178" rpy="0 0 0"/>
      <mass value="2.30339938771869"/>
      <inertia ixx="0.0156098024078732" ixy="-4.75479645197283e-08" ixz="-1.17852233217589e-07" iyy="0.0153476851366831" iyz="0.00319215869825882" izz="0.0044071430916942"/>
    </inertial>
  </link>
  <!-- [A] -->
  <joint name="lwr_a2" type="revolute">
    <parent link="lwr_link_1"/>
    <child link="lwr_link_2"/>
    <origin xyz="0 0 0.2085" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="176" velocity="1.9198621771937625"/>
  </joint>
  <!-- [B] link_2, unchanged. -->
  <link name="lwr_link_2">
    <inertial>
      <origin xyz="1.26774962153076e-06 -0.032746486541291 0.0736556727355962" rpy="0 0 0"/>
      <mass value="2.30343543179071"/>
      <inertia ixx="0.0142348526057094" ixy="-3.73763310100809e-08" ixz="1.70703603169075e-07" iyy="0.0141319978448755" iyz="0.00228090337255746" izz="0.00424792208583136"/>
    </inertial>
  </link>
  <!-- [A] -->
  <joint name="lwr_a3" type="revolute">
    <parent link="lwr_link_2"/>
    <child link="lwr_link_3"/>
    <origin xyz="0 0 0.1915" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="100" velocity="2.234021442552742"/>
  </joint>
  <!-- [B] link_3, unchanged. -->
  <link name="lwr_link_3">
    <inertial>
      <origin xyz="-1.40921289121243e-06 -0.0233297626126898 0.11815047247629" rpy="0 0 0"/>
      <mass value="2.30342143971329"/>
      <inertia ixx="0.0156098024078732" ixy="4.75479645197283e-08" ixz="1.17852233217589e-07" iyy="0.0153476851366831" iyz="-0.00319215869825882" izz="0.0044071430916942"/>
    </inertial>
  </link>
  <!-- [A] -->
  <joint name="lwr_a4" type="revolute">
    <parent link="lwr_link_3"/>
    <child link="lwr_link_4"/>
    <origin xyz="0 0 0.2085" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="100" velocity="2.234021442552742"/>
  </joint>
  <!-- [B] link_4, unchanged. -->
  <link name="lwr_link_4">
    <inertial>
      <origin xyz="1.12239473548659e-07 0.0327442387470235 0.073658815701594" rpy="0 0 0"/>
      <mass value="2.30343586527606"/>
      <inertia ixx="0.0142336552604204" ixy="-5.89296043886227e-08" ixz="-1.568273589226e-07" iyy="0.0141315528954361" iyz="-0.00228056254422505" izz="0.00424816761410708"/>
    </inertial>
  </link>
  <!-- [A] -->
  <joint name="lwr_a5" type="revolute">
    <parent link="lwr_link_4"/>
    <child link="lwr_link_5"/>
    <origin xyz="0 0 0.1915" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="100" velocity="3.5604716740684323"/>
  </joint>
  <!-- [B] link_5, unchanged. -->
  <link name="lwr_link_5">
    <inertial>
      <origin xyz="-6.00824789920296e-07 0.0207751869661564 0.0862053948486382" rpy="0 0 0"/>
      <mass value="1.60059828363332"/>
      <inertia ixx="0.00880806620496216" ixy="1.22820321842462e-07" ixz="-5.66844221164893e-08" iyy="0.00813520145401624" iyz="0.00261443543508601" izz="0.00359712267754715"/>
    </inertial>
  </link>
  <!-- [A] -->
  <joint name="lwr_a6" type="revolute">
    <parent link="lwr_link_5"/>
    <child link="lwr_link_6"/>
    <origin xyz="0 0 0.1985" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="38" velocity="3.2114058236695664"/>
  </joint>
  <!-- [B] mass and centre of mass of link_6. DEVIATION: [B]'s tensor (ixx 0.0299, izz 0.0324 kg m^2) means a radius of gyration of ~0.14 m for a wrist ~0.12 m across, about 10x too large; we use the project's estimate, a solid cylinder of radius 0.06 m and height 0.12 m about its centre of mass: ixx = iyy = m (3 r^2 + h^2) / 12, izz = m r^2 / 2. Estimate, not a measurement. -->
  <link name="lwr_link_6">
    <inertial>
      <origin xyz="-2.64519244286276e-08 -0.00451753627467652 -0.00295324741635017" rpy="0 0 0"/>
      <mass value="1.49302436988808"/>
      <inertia ixx="0.0031353511767649683" ixy="0" ixz="0" iyy="0.0031353511767649683" iyz="0" izz="0.0026874438657985443"/>
    </inertial>
  </link>
  <!-- [A] -->
  <joint name="lwr_a7" type="revolute">
    <parent link="lwr_link_6"/>
    <child link="lwr_link_7"/>
    <origin xyz="0 0 0.078" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="38" velocity="3.2114058236695664"/>
  </joint>
  <!-- [B] mass and centre of mass of link_7 (the flange). DEVIATION: [B]'s tensor (0.042 kg m^2 for 0.11 kg) is physically implausible for a flange disc; we use the project's estimate, a solid cylinder of radius 0.04 m and height 0.03 m: ixx = iyy = m (3 r^2 + h^2) / 12, izz = m r^2 / 2. Estimate, not a measurement. -->
  <link name="lwr_link_7">
    <inertial>
      <origin xyz="0 0 -0.015814675599801" rpy="0 0 0"/>
      <mass value="0.108688241139613"/>
      <inertia ixx="5.162691454131617e-05" ixy="0" ixz="0" iyy="5.162691454131617e-05" iyz="0" izz="8.69505929116904e-05"/>
    </inertial>
  </link>
  <!-- The mechanical flange (tool mounting plane): the frame of lwr_link_7, 78 mm above A6 [A]. -->
  <joint name="lwr_flange_joint" type="fixed">
    <parent link="lwr_link_7"/>
    <child link="lwr_flange"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="lwr_flange"/>
</robot>
