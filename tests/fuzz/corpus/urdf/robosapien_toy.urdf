<?xml version="1.0"?>
<!--
  WowWee RoboSapien V1 (2004 toy), as a few rigid boxes. The head does not move relative to the
  body; a wide-angle camera is fixed in the head, pitched down (as on the imitative-RL paper's robot)
  so that it sees the ball at the feet and a goal at once.

  Sources of the numbers (approximations of the real toy, not a CAD model):
  - Overall: WowWee product sheet: about 34 cm (13.5 in) tall, about 2 kg with its batteries.
    Our links sum to 2.00 kg and the head top is 0.34 m above the ground.
  - The four D cells (about 140 g each) sit in the feet, so the feet are the heaviest links after
    the torso; the rest (seven motors, gearboxes, shell) is split by volume.
  - Foot about 140 x 80 mm, shoulders about 0.30 m across the arms (photographs, scaled by height).
  - Camera pitch 0.70 rad (40 deg) down: with a 90 deg vertical field of view it sees from 85 deg
    below the horizon (the ball at the toes) to 5 deg above (a post's middle at 6 m).
  - Inertias: solid boxes/cylinders of the link's mass, I = m (b^2 + c^2) / 12 etc.
  Frames: x forward, y left, z up (REP-103). The root link is the torso, its origin at the torso
  centre 0.20 m above the ground.
-->
<robot name="robosapien">
  <link name="torso">
    <!-- shell, seven drive motors and gearboxes, controller board -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.75"/>
      <inertia ixx="0.003556" ixy="0" ixz="0" iyy="0.001956" iyz="0" izz="0.0034"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.12 0.20 0.13"/></geometry>
    </collision>
  </link>

  <link name="head">
    <inertial>
      <origin xyz="0 0 0.0375" rpy="0 0 0"/>
      <mass value="0.14"/>
      <inertia ixx="0.000182" ixy="0" ixz="0" iyy="0.00016" iyz="0" izz="0.000211"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0.0375" rpy="0 0 0"/>
      <geometry><box size="0.09 0.10 0.075"/></geometry>
    </collision>
  </link>
  <joint name="neck" type="fixed">
    <parent link="torso"/>
    <child link="head"/>
    <origin xyz="0 0 0.065" rpy="0 0 0"/>
  </joint>

  <link name="camera">
    <!-- wide-angle webcam lens on the head's front face; optical axis +x -->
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
    <origin xyz="0.05 0 0.04" rpy="0 0.70 0"/>
  </joint>

  <link name="left_arm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.10"/>
      <inertia ixx="0.000262" ixy="0" ixz="0" iyy="0.000262" iyz="0" izz="0.0000417"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.17"/></geometry>
    </collision>
  </link>
  <joint name="left_shoulder" type="fixed">
    <parent link="torso"/>
    <child link="left_arm"/>
    <origin xyz="0 0.125 -0.015" rpy="0 0 0"/>
  </joint>

  <link name="right_arm">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.10"/>
      <inertia ixx="0.000262" ixy="0" ixz="0" iyy="0.000262" iyz="0" izz="0.0000417"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.05 0.17"/></geometry>
    </collision>
  </link>
  <joint name="right_shoulder" type="fixed">
    <parent link="torso"/>
    <child link="right_arm"/>
    <origin xyz="0 -0.125 -0.015" rpy="0 0 0"/>
  </joint>

  <link name="left_leg">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.00017" ixy="0" ixz="0" iyy="0.00017" iyz="0" izz="0.00009"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.10"/></geometry>
    </collision>
  </link>
  <joint name="left_hip" type="fixed">
    <parent link="torso"/>
    <child link="left_leg"/>
    <origin xyz="0 0.055 -0.115" rpy="0 0 0"/>
  </joint>

  <link name="right_leg">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.15"/>
      <inertia ixx="0.00017" ixy="0" ixz="0" iyy="0.00017" iyz="0" izz="0.00009"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.06 0.06 0.10"/></geometry>
    </collision>
  </link>
  <joint name="right_hip" type="fixed">
    <parent link="torso"/>
    <child link="right_leg"/>
    <origin xyz="0 -0.055 -0.115" rpy="0 0 0"/>
  </joint>

  <link name="left_foot">
    <!-- two D cells inside -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.30"/>
      <inertia ixx="0.000191" ixy="0" ixz="0" iyy="0.000521" iyz="0" izz="0.00065"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.14 0.08 0.035"/></geometry>
    </collision>
  </link>
  <joint name="left_ankle" type="fixed">
    <parent link="left_leg"/>
    <child link="left_foot"/>
    <origin xyz="0.02 0 -0.0675" rpy="0 0 0"/>
  </joint>

  <link name="right_foot">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.30"/>
      <inertia ixx="0.000191" ixy="0" ixz="0" iyy="0.000521" iyz="0" izz="0.00065"/>
    </inertial>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.14 0.08 0.035"/></geometry>
    </collision>
  </link>
  <joint name="right_ankle" type="fixed">
    <parent link="right_leg"/>
    <child link="right_foot"/>
    <origin xyz="0.02 0 -0.0675" rpy="0 0 0"/>
  </joint>
</robot>

