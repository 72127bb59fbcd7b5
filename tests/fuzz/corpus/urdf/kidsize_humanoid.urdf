<?xml version="1.0"?>
<!--
  A KidSize humanoid in the style of the ROBOTIS DARwIn-OP, as a few rigid boxes.

  Sources of the numbers (approximations of the real robot, not a CAD model):
  - Overall: DARwIn-OP e-manual "Specifications": height 454.5 mm, weight 2.8 kg (2.9 kg with
    the battery pack), 20 Dynamixel MX-28 servos. Our links sum to 2.90 kg and the head top is at
    0.452 m when the robot stands on its feet.
  - Servos: MX-28 (e-manual): 72 g each, stall torque 2.5 N m at 12 V, no-load speed 55 rpm
    (5.76 rad/s). The head joints use effort 2.5 N m and velocity 5.0 rad/s (below no-load speed,
    as the head carries the camera).
  - Head pan limit +-135 deg and tilt limit +-90 deg: the head-actuation paper's robot.
  - Foot 104 x 66 mm (e-manual dimension drawing); leg, torso and arm boxes are sized so that the
    stance is about 0.13 m wide at the feet and 0.24 m across the arms, as in photographs.
  - Inertias: solid boxes/cylinders of the link's mass, I = m (b^2 + c^2) / 12 etc.
  Frames: x forward, y left, z up (REP-103). The root link is the torso, its origin at the torso
  centre 0.29 m above the ground. Positive head_tilt pitches the head down.
-->
<robot name="kidsize">
  <link name="torso">
    <!-- body, CM-730 controller, battery: the rest of the 2.9 kg after legs, arms and head -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.09"/>
      <inertia ixx="0.003633" ixy="0" ixz="0" iyy="0.002217" iyz="0" izz="0.003233"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.10 0.16 0.12"/></geometry>
    </collision>
  </link>

  <link name="left_arm">
    <!-- three MX-28 servos and brackets -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.000867" ixy="0" ixz="0" iyy="0.000867" iyz="0" izz="0.0000667"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.20"/></geometry>
    </collision>
  </link>
  <joint name="left_shoulder" type="fixed">
    <parent link="torso"/>
    <child link="left_arm"/>
    <origin xyz="0 0.10 -0.04" rpy="0 0 0"/>
  </joint>

  <link name="right_arm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.25"/>
      <inertia ixx="0.000867" ixy="0" ixz="0" iyy="0.000867" iyz="0" izz="0.0000667"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.04 0.04 0.20"/></geometry>
    </collision>
  </link>
  <joint name="right_shoulder" type="fixed">
    <parent link="torso"/>
    <child link="right_arm"/>
    <origin xyz="0 -0.10 -0.04" rpy="0 0 0"/>
  </joint>

  <link name="left_leg">
    <!-- six MX-28 servos (0.43 kg) and brackets, thigh and shin as one box (knees slightly bent) -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.45"/>
      <inertia ixx="0.001635" ixy="0" ixz="0" iyy="0.001635" iyz="0" izz="0.00027"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.20"/></geometry>
    </collision>
  </link>
  <joint name="left_hip" type="fixed">
    <parent link="torso"/>
    <child link="left_leg"/>
    <origin xyz="0 0.037 -0.16" rpy="0 0 0"/>
  </joint>

  <link name="right_leg">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.45"/>
      <inertia ixx="0.001635" ixy="0" ixz="0" iyy="0.001635" iyz="0" izz="0.00027"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.20"/></geometry>
    </collision>
  </link>
  <joint name="right_hip" type="fixed">
    <parent link="torso"/>
    <child link="right_leg"/>
    <origin xyz="0 -0.037 -0.16" rpy="0 0 0"/>
  </joint>

  <link name="left_foot">
    <!-- sole plate 104 x 66 mm -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="0.0000350" ixy="0" ixz="0" iyy="0.0000781" iyz="0" izz="0.0001011"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.104 0.066 0.03"/></geometry>
    </collision>
  </link>
  <joint name="left_ankle" type="fixed">
    <parent link="left_leg"/>
    <child link="left_foot"/>
    <origin xyz="0.012 0 -0.115" rpy="0 0 0"/>
  </joint>

  <link name="right_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="0.0000350" ixy="0" ixz="0" iyy="0.0000781" iyz="0" izz="0.0001011"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.104 0.066 0.03"/></geometry>
    </collision>
  </link>
  <joint name="right_ankle" type="fixed">
    <parent link="right_leg"/>
    <child link="right_foot"/>
    <origin xyz="0.012 0 -0.115" rpy="0 0 0"/>
  </joint>

  <link name="neck">
    <!-- the pan servo (MX-28, 72 g) and its horn -->
    <inertial>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <mass value="0.08"/>
      <inertia ixx="0.0000140" ixy="0" ixz="0" iyy="0.0000140" iyz="0" izz="0.0000160"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.015" rpy="0 0 0"/>
      <geometry><cylinder radius="0.02" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="head_pan" type="revolute">
    <parent link="torso"/>
    <child link="neck"/>
    <origin xyz="0 0 0.06" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.35619" upper="2.35619" velocity="5.0" effort="2.5"/>
  </joint>

  <link name="head">
    <!-- tilt servo, camera board and head shell -->
    <inertial>
      <origin xyz="0.01 0 0.035" rpy="0 0 0"/>
      <mass value="0.16"/>
      <inertia ixx="0.0001830" ixy="0" ixz="0" iyy="0.0001604" iyz="0" izz="0.0001933"/>
    </inertial>
    <collision>
      <origin xyz="0.01 0 0.035" rpy="0 0 0"/>
      <geometry><box size="0.08 0.09 0.075"/></geometry>
    </collision>
  </link>
  <joint name="head_tilt" type="revolute">
    <parent link="neck"/>
    <child link="head"/>
    <origin xyz="0 0 0.03" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.570796" upper="1.570796" velocity="5.0" effort="2.5"/>
  </joint>

  <link name="camera">
    <!-- USB camera lens (Logitech C905 class) behind the head's front face; optical axis +x -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.01"/>
      <inertia ixx="0.0000005" ixy="0" ixz="0" iyy="0.0000003" iyz="0" izz="0.0000003"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.570796 0"/>
      <geometry><cylinder radius="0.01" length="0.01"/></geometry>
    </collision>
  </link>
  <joint name="camera_mount" type="fixed">
    <parent link="head"/>
    <child link="camera"/>
    <origin xyz="0.045 0 0.04" rpy="0 0 0"/>
  </joint>
</robot>

