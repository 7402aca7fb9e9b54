<?xml version="1.0"?>
<!--
  UCB/NSK two-axis SCARA direct-drive manipulator of Yao (1996), chapter 7, Fig. 7.1 and eq. (7.80).

  Planar arm, both joint axes vertical (+z), so gravity (-z) exerts no joint torque: G(q) = 0.
  Joint spacing 0.36 m (joint 1 -> joint 2) and 0.24 m (joint 2 -> payload site "tip").
  Torque limits 245 N.m (NSK RS1410) and 39.2 N.m (NSK RS608); speed limit 1.1 rps = 6.9115 rad/s.

  How the inertial numbers were chosen (Pinocchio's M(q), armature included, equals (7.80) exactly):
  for vertical axes only the z-inertias about the joint axes and the first moment of link 2 matter,
      p1 = J1 + Izz1(about joint 1) + Izz2(about joint 2) + m2 l1^2,  p2 = Izz2(about joint 2),
      p3 = l1 * m2 * c2  (c2 = centre of mass of link 2 along its x axis),   J2 = 0 (see below),
  with pa1 = 3.1623, pa2 = 0.1062, pa3 = 0.17285 [kg.m^2] and l1 = 0.36 m.
  * Motor 1's rotor (0.267 kg.m^2, Fig. 7.1) turns with joint 1 about a fixed axis: it is the armature
    J1 of joint 1 (ucb_nsk_scara.json, "armature"; a URDF cannot carry armature).
  * Motor 2's rotor (0.0077 kg.m^2) is direct-drive: it turns with link 2 at the absolute rate
    q1' + q2', so it is part of link 2's rigid body (not a Pinocchio armature, which would add to M22
    but not to M12 and break M22 = constant part of M12 of (7.80)). Hence armature(joint 2) = 0.
  * link_2: Fig. 7.1's mass m2 = 4.85 kg; c2 = pa3 / (0.36 * 4.85) = 0.09899770904925545 m;
    Izz about its centre of mass = pa2 - m2 c2^2 = 0.05866734997454499 kg.m^2 (then Izz about joint 2 =
    pa2 = 0.1062: Fig. 7.1's 0.099 kg.m^2 link inertia plus the 0.0077 rotor gives 0.1067, within 0.5 %).
  * link_1: Fig. 7.1's aluminium link, 10.6 kg, Izz = 0.565 kg.m^2 about its centre of mass, placed at
    mid-length of the 610 mm link centred on the joints (0.18 m; the figure gives no position).
  * motor_2_stator (fixed to link_1 at joint 2): a solid cylinder of radius 0.075 m, height 0.1 m, whose
    mass m_s closes p1:  m_s (0.36^2 + 0.075^2/2) = pa1 - J1 - (0.565 + 10.6*0.18^2) - pa2 - m2*0.36^2
    = 1.2521 kg.m^2  =>  m_s = 9.456055885962432 kg (Izz about its axis 0.02659515717926934 kg.m^2).
  * Ixx, Iyy of the links (irrelevant for vertical axes) are chosen as those of a flat plate:
    Ixx = 0.1 Izz, Iyy = 0.95 Izz, so every pseudo-inertia is positive definite.
  * The payload law (0.24 m beyond joint 2, 0.0068 kg.m^2 per kg about its own centre of mass) is in
    ucb_nsk_scara.json; arc_pin.load_robot("ucb_nsk_scara", payload_mass=mp) attaches it at frame "tip".
  * Joint friction (<dynamics>): the dissertation gives none (it lumps friction into the bounded
    uncertainty with h_f = 9 N.m); the nominal values here (viscous 1.0 / 0.3 N.m.s/rad, Coulomb
    3.0 / 1.0 N.m) stay below that bound at the chapter-7 test trajectory's peak speeds (4.7, 4.2 rad/s).
  * Joint position limits are not stated in the dissertation; they are set wide enough for the
    section 7.4.1 trajectory (q1 in [0, 3.3] rad, q2 in [0, 2.31] rad).
  Visual/collision geometry is simple boxes and cylinders so a viewer can draw the arm.
-->
<robot name="ucb_nsk_scara">
  <material name="base_grey"><color rgba="0.35 0.35 0.38 1"/></material>
  <material name="aluminium"><color rgba="0.78 0.80 0.83 1"/></material>
  <material name="motor_black"><color rgba="0.12 0.12 0.12 1"/></material>
  <material name="payload_orange"><color rgba="0.95 0.55 0.10 1"/></material>

  <link name="base_link">
    <visual>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.3"/></geometry>
      <material name="base_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.12" length="0.3"/></geometry>
    </collision>
  </link>

  <joint name="joint_1" type="revolute">
    <parent link="base_link"/>
    <child link="link_1"/>
    <origin xyz="0 0 0.33" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="245.0" velocity="6.911503837897545"/>
    <dynamics damping="1.0" friction="3.0"/>
  </joint>

  <link name="link_1">
    <inertial>
      <origin xyz="0.18 0 0" rpy="0 0 0"/>
      <mass value="10.6"/>
      <inertia ixx="0.0565" ixy="0" ixz="0" iyy="0.53675" iyz="0" izz="0.565"/>
    </inertial>
    <visual>
      <origin xyz="0.18 0 0" rpy="0 0 0"/>
      <geometry><box size="0.61 0.10 0.05"/></geometry>
      <material name="aluminium"/>
    </visual>
    <collision>
      <origin xyz="0.18 0 0" rpy="0 0 0"/>
      <geometry><box size="0.61 0.10 0.05"/></geometry>
    </collision>
  </link>

  <joint name="motor_2_mount" type="fixed">
    <parent link="link_1"/>
    <child link="motor_2_stator"/>
    <origin xyz="0.36 0 0" rpy="0 0 0"/>
  </joint>

  <link name="motor_2_stator">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="9.456055885962432"/>
      <inertia ixx="0.02117762516127003" ixy="0" ixz="0" iyy="0.02117762516127003" iyz="0"
               izz="0.02659515717926934"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.1"/></geometry>
      <material name="motor_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.075" length="0.1"/></geometry>
    </collision>
  </link>

  <joint name="joint_2" type="revolute">
    <parent link="link_1"/>
    <child link="link_2"/>
    <origin xyz="0.36 0 0.085" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.9" upper="2.9" effort="39.2" velocity="6.911503837897545"/>
    <dynamics damping="0.3" friction="1.0"/>
  </joint>

  <link name="link_2">
    <inertial>
      <origin xyz="0.09899770904925545 0 0" rpy="0 0 0"/>
      <mass value="4.85"/>
      <inertia ixx="0.005866734997454499" ixy="0" ixz="0" iyy="0.055733982475817734" iyz="0"
               izz="0.05866734997454499"/>
    </inertial>
    <visual>
      <origin xyz="0.12 0 0" rpy="0 0 0"/>
      <geometry><box size="0.38 0.07 0.04"/></geometry>
      <material name="aluminium"/>
    </visual>
    <collision>
      <origin xyz="0.12 0 0" rpy="0 0 0"/>
      <geometry><box size="0.38 0.07 0.04"/></geometry>
    </collision>
  </link>

  <joint name="tip_joint" type="fixed">
    <parent link="link_2"/>
    <child link="tip"/>
    <origin xyz="0.24 0 0" rpy="0 0 0"/>
  </joint>

  <!-- Payload site: massless; the payload body is added by arc_pin.load_robot(payload_mass=...). -->
  <link name="tip">
    <visual>
      <origin xyz="0 0 0.035" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.03"/></geometry>
      <material name="payload_orange"/>
    </visual>
  </link>
</robot>
