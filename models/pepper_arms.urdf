<?xml version="1.0"?>
<!--
  Pepper's arms and head: our own URDF, written from SoftBank's published Pepper URDF (robot
  "JulietteY20MP"). Joint origins, axes, limits (rad, rad/s, N m), masses and inertias are the official
  values; the geometry is primitive (cylinders, spheres, boxes) in Pepper's proportions, white and grey.

  The root link is `torso`. The legs are a fixed chain hanging below it that puts the shoulders at
  their real height above the floor: the official chain base_footprint -> Tibia (+0.334 z),
  KneePitch (Tibia -> Pelvis, frozen at 0), HipPitch (Pelvis -> Hip, +0.268 z, frozen at 0) and
  HipRoll (Hip -> torso, (-2e-05, 0, 0.079), frozen at 0), written here from torso downwards with
  the inverse offsets. The base is fixed: those links are welded to the world, so they carry no
  inertial. `base_footprint` lies on the floor (z = 0); the converter places it at the world origin.

  Regenerate the MJCF with `pepper-imitate build-model` after editing this file.
-->
<robot name="pepper_arms">
  <material name="white"><color rgba="0.93 0.93 0.92 1"/></material>
  <material name="grey"><color rgba="0.55 0.57 0.6 1"/></material>
  <material name="dark"><color rgba="0.12 0.12 0.14 1"/></material>

  <!-- torso: chest and shoulders; the tablet is the dark box on the chest -->
  <link name="torso">
    <inertial>
      <origin xyz="0.00322 0 0.12871" rpy="0 0 0"/>
      <mass value="3.99533"/>
      <inertia ixx="0.0452761" ixy="0" ixz="0.00499091" iyy="0.0432702" iyz="-0.000266886" izz="0.0258881"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <geometry><cylinder radius="0.105" length="0.2"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <geometry><cylinder radius="0.105" length="0.2"/></geometry>
    </collision>
    <visual>
      <origin xyz="0 0 0.22" rpy="0 0 0"/>
      <geometry><sphere radius="0.105"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.22" rpy="0 0 0"/>
      <geometry><sphere radius="0.105"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.1 0 0.13" rpy="0 0 0"/>
      <geometry><box size="0.014 0.18 0.13"/></geometry>
      <material name="dark"/>
    </visual>
    <collision>
      <origin xyz="0.1 0 0.13" rpy="0 0 0"/>
      <geometry><box size="0.014 0.18 0.13"/></geometry>
    </collision>
  </link>
  <!-- fixed leg chain, torso downwards (official joints inverted, all frozen at 0) -->
  <joint name="HipRoll" type="fixed">
    <parent link="torso"/>
    <child link="Hip"/>
    <origin xyz="2e-05 0 -0.079" rpy="0 0 0"/>
  </joint>
  <link name="Hip">
    <visual>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.1"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.02" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.1"/></geometry>
    </collision>
  </link>
  <joint name="HipPitch" type="fixed">
    <parent link="Hip"/>
    <child link="Pelvis"/>
    <origin xyz="0 0 -0.268" rpy="0 0 0"/>
  </joint>
  <link name="Pelvis">
    <visual>
      <origin xyz="0 0 0.134" rpy="0 0 0"/>
      <geometry><cylinder radius="0.095" length="0.268"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.134" rpy="0 0 0"/>
      <geometry><cylinder radius="0.095" length="0.268"/></geometry>
    </collision>
  </link>
  <joint name="KneePitch" type="fixed">
    <parent link="Pelvis"/>
    <child link="Tibia"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <!-- the skirt over the wheeled base, widening towards the floor; visual only: its top is 0.33 m above the floor,
       and no arm geom reaches below 0.46 m (shoulders at 0.91 m) -->
  <link name="Tibia">
    <visual>
      <origin xyz="0 0 -0.05" rpy="0 0 0"/>
      <geometry><cylinder radius="0.115" length="0.1"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.145" length="0.1"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.242" rpy="0 0 0"/>
      <geometry><cylinder radius="0.18" length="0.084"/></geometry>
      <material name="white"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.309" rpy="0 0 0"/>
      <geometry><cylinder radius="0.22" length="0.05"/></geometry>
      <material name="grey"/>
    </visual>
  </link>
  <joint name="base_footprint_joint" type="fixed">
    <parent link="Tibia"/>
    <child link="base_footprint"/>
    <origin xyz="0 0 -0.334" rpy="0 0 0"/>
  </joint>
  <!-- on the floor, below the robot's centre -->
  <link name="base_footprint"/>

  <!-- left arm (robot's left; mirrors the demonstrator) -->
  <joint name="LShoulderPitch" type="revolute">
    <parent link="torso"/>
    <child link="LShoulder"/>
    <origin xyz="-0.057 0.14974 0.22582" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.08567" upper="2.08567" velocity="7.33998" effort="5.428"/>
  </joint>
  <link name="LShoulder">
    <inertial>
      <origin xyz="0.00018 -0.01856 0.00099" rpy="0 0 0"/>
      <mass value="0.3125"/>
      <inertia ixx="0.000361198" ixy="-1.98347e-06" ixz="6.35907e-07" iyy="0.000137229" iyz="-5.68878e-06" izz="0.000399194"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
  </link>
  <joint name="LShoulderRoll" type="revolute">
    <parent link="LShoulder"/>
    <child link="LBicep"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.00872665" upper="1.56207" velocity="9.22756" effort="2.666"/>
  </joint>
  <link name="LBicep">
    <inertial>
      <origin xyz="0.08151 0.01284 -0.01017" rpy="0 0 0"/>
      <mass value="0.50527"/>
      <inertia ixx="0.000500872" ixy="-3.55918e-05" ixz="8.51263e-05" iyy="0.00126284" iyz="9.06813e-06" izz="0.00115718"/>
    </inertial>
    <visual>
      <origin xyz="0.095 0.0075 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.037" length="0.13"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.095 0.0075 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.037" length="0.13"/></geometry>
    </collision>
  </link>
  <joint name="LElbowYaw" type="revolute">
    <parent link="LBicep"/>
    <child link="LElbow"/>
    <origin xyz="0.1812 0.015 0.00013" rpy="0 -0.157079 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.08567" upper="2.08567" velocity="7.33998" effort="5.428"/>
  </joint>
  <link name="LElbow">
    <inertial>
      <origin xyz="-0.02297 -0.00019 0.00119" rpy="0 0 0"/>
      <mass value="0.27495"/>
      <inertia ixx="0.000122971" ixy="9.86024e-07" ixz="-2.55838e-05" iyy="0.000331766" iyz="-1.98925e-06" izz="0.000303047"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.036"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.036"/></geometry>
    </collision>
  </link>
  <joint name="LElbowRoll" type="revolute">
    <parent link="LElbow"/>
    <child link="LForeArm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.56207" upper="-0.00872665" velocity="9.22756" effort="2.666"/>
  </joint>
  <link name="LForeArm">
    <inertial>
      <origin xyz="0.0593 0.00271 -0.01014" rpy="0 0 0"/>
      <mass value="0.16579"/>
      <inertia ixx="0.00156513" ixy="1.47517e-05" ixz="-6.05746e-05" iyy="0.00173219" iyz="-1.7619e-07" izz="0.000273081"/>
    </inertial>
    <visual>
      <origin xyz="0.08 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.031" length="0.11"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.08 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.031" length="0.11"/></geometry>
    </collision>
  </link>
  <joint name="LWristYaw" type="revolute">
    <parent link="LForeArm"/>
    <child link="l_wrist"/>
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.82387" upper="1.82387" velocity="17.3835" effort="0.2014"/>
  </joint>
  <link name="l_wrist">
    <inertial>
      <origin xyz="0.03536 -0.00072 -0.00207" rpy="0 0 0"/>
      <mass value="0.27555"/>
      <inertia ixx="0.000151643" ixy="1.06629e-05" ixz="2.89509e-06" iyy="0.000431099" iyz="-3.13715e-06" izz="0.000456172"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.03" length="0.03"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.03" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="LHandMount" type="fixed">
    <parent link="l_wrist"/>
    <child link="l_hand"/>
    <origin xyz="0.025 0 0" rpy="0 0 0"/>
  </joint>
  <link name="l_hand">
    <visual>
      <origin xyz="0.015 0 -0.005" rpy="0 0 0"/>
      <geometry><sphere radius="0.028"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.015 0 -0.005" rpy="0 0 0"/>
      <geometry><sphere radius="0.028"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.055 -0.004 -0.008" rpy="0 0 0"/>
      <geometry><box size="0.05 0.045 0.022"/></geometry>
    </collision>
  </link>
  <!-- the fingers: LHand is the open fraction (0.02 closed .. 0.98 open, NAOqi's), here the angle (rad) they
       turn about the hand's y axis; straight at 0.98, curled 55 deg at 0.02; the collision box above covers them -->
  <joint name="LHand" type="revolute">
    <parent link="l_hand"/>
    <child link="l_fingers"/>
    <origin xyz="0.03 -0.004 -0.008" rpy="0 -0.98 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.02" upper="0.98" velocity="12.56" effort="0.144"/>
  </joint>
  <link name="l_fingers">
    <inertial>
      <origin xyz="0.025 0 0" rpy="0 0 0"/>
      <mass value="0.002"/>
      <inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/>
    </inertial>
    <visual>
      <origin xyz="0.025 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.045 0.022"/></geometry>
      <material name="white"/>
    </visual>
  </link>

  <!-- right arm (robot's right; mirrors the demonstrator) -->
  <joint name="RShoulderPitch" type="revolute">
    <parent link="torso"/>
    <child link="RShoulder"/>
    <origin xyz="-0.057 -0.14974 0.22582" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.08567" upper="2.08567" velocity="7.33998" effort="5.428"/>
  </joint>
  <link name="RShoulder">
    <inertial>
      <origin xyz="0.00018 0.01856 0.00099" rpy="0 0 0"/>
      <mass value="0.3125"/>
      <inertia ixx="0.000361198" ixy="1.98347e-06" ixz="6.35907e-07" iyy="0.000137229" iyz="5.68878e-06" izz="0.000399194"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.045"/></geometry>
    </collision>
  </link>
  <joint name="RShoulderRoll" type="revolute">
    <parent link="RShoulder"/>
    <child link="RBicep"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.56207" upper="-0.00872665" velocity="9.22756" effort="2.666"/>
  </joint>
  <link name="RBicep">
    <inertial>
      <origin xyz="0.08151 -0.01284 -0.01017" rpy="0 0 0"/>
      <mass value="0.50527"/>
      <inertia ixx="0.000500872" ixy="3.55918e-05" ixz="8.51263e-05" iyy="0.00126284" iyz="-9.06813e-06" izz="0.00115718"/>
    </inertial>
    <visual>
      <origin xyz="0.095 -0.0075 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.037" length="0.13"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.095 -0.0075 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.037" length="0.13"/></geometry>
    </collision>
  </link>
  <joint name="RElbowYaw" type="revolute">
    <parent link="RBicep"/>
    <child link="RElbow"/>
    <origin xyz="0.1812 -0.015 0.00013" rpy="0 -0.157079 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.08567" upper="2.08567" velocity="7.33998" effort="5.428"/>
  </joint>
  <link name="RElbow">
    <inertial>
      <origin xyz="-0.02297 0.00019 0.00119" rpy="0 0 0"/>
      <mass value="0.27495"/>
      <inertia ixx="0.000122971" ixy="-9.86024e-07" ixz="-2.55838e-05" iyy="0.000331766" iyz="1.98925e-06" izz="0.000303047"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.036"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.036"/></geometry>
    </collision>
  </link>
  <joint name="RElbowRoll" type="revolute">
    <parent link="RElbow"/>
    <child link="RForeArm"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="0.00872665" upper="1.56207" velocity="9.22756" effort="2.666"/>
  </joint>
  <link name="RForeArm">
    <inertial>
      <origin xyz="0.0593 -0.00271 -0.01014" rpy="0 0 0"/>
      <mass value="0.16579"/>
      <inertia ixx="0.00156513" ixy="-1.47517e-05" ixz="-6.05746e-05" iyy="0.00173219" iyz="1.7619e-07" izz="0.000273081"/>
    </inertial>
    <visual>
      <origin xyz="0.08 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.031" length="0.11"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.08 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.031" length="0.11"/></geometry>
    </collision>
  </link>
  <joint name="RWristYaw" type="revolute">
    <parent link="RForeArm"/>
    <child link="r_wrist"/>
    <origin xyz="0.15 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.82387" upper="1.82387" velocity="17.3835" effort="0.2014"/>
  </joint>
  <link name="r_wrist">
    <inertial>
      <origin xyz="0.03536 0.00072 -0.00207" rpy="0 0 0"/>
      <mass value="0.27555"/>
      <inertia ixx="0.000151643" ixy="-1.06629e-05" ixz="2.89509e-06" iyy="0.000431099" iyz="3.13715e-06" izz="0.000456172"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.03" length="0.03"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.03" length="0.03"/></geometry>
    </collision>
  </link>
  <joint name="RHandMount" type="fixed">
    <parent link="r_wrist"/>
    <child link="r_hand"/>
    <origin xyz="0.025 0 0" rpy="0 0 0"/>
  </joint>
  <link name="r_hand">
    <visual>
      <origin xyz="0.015 0 -0.005" rpy="0 0 0"/>
      <geometry><sphere radius="0.028"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="0.015 0 -0.005" rpy="0 0 0"/>
      <geometry><sphere radius="0.028"/></geometry>
    </collision>
    <collision>
      <origin xyz="0.055 0.004 -0.008" rpy="0 0 0"/>
      <geometry><box size="0.05 0.045 0.022"/></geometry>
    </collision>
  </link>
  <!-- the fingers: RHand is the open fraction (0.02 closed .. 0.98 open, NAOqi's), here the angle (rad) they
       turn about the hand's y axis; straight at 0.98, curled 55 deg at 0.02; the collision box above covers them -->
  <joint name="RHand" type="revolute">
    <parent link="r_hand"/>
    <child link="r_fingers"/>
    <origin xyz="0.03 0.004 -0.008" rpy="0 -0.98 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0.02" upper="0.98" velocity="12.56" effort="0.144"/>
  </joint>
  <link name="r_fingers">
    <inertial>
      <origin xyz="0.025 0 0" rpy="0 0 0"/>
      <mass value="0.002"/>
      <inertia ixx="1.1e-09" ixy="0" ixz="0" iyy="1.1e-09" iyz="0" izz="1.1e-09"/>
    </inertial>
    <visual>
      <origin xyz="0.025 0 0" rpy="0 0 0"/>
      <geometry><box size="0.05 0.045 0.022"/></geometry>
      <material name="white"/>
    </visual>
  </link>

  <!-- head -->
  <joint name="HeadYaw" type="revolute">
    <parent link="torso"/>
    <child link="Neck"/>
    <origin xyz="-0.038 0 0.3089" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.08567" upper="2.08567" velocity="7.33998" effort="5.428"/>
  </joint>
  <link name="Neck">
    <inertial>
      <origin xyz="-0.00207 0 -0.02636" rpy="0 0 0"/>
      <mass value="0.27391"/>
      <inertia ixx="0.000343501" ixy="0" ixz="-1.88563e-05" iyy="0.000493898" iyz="2.09863e-06" izz="0.000215252"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.06"/></geometry>
      <material name="grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.01" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.06"/></geometry>
    </collision>
  </link>
  <joint name="HeadPitch" type="revolute">
    <parent link="Neck"/>
    <child link="Head"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.706858" upper="0.637045" velocity="9.22756" effort="2.666"/>
  </joint>
  <link name="Head">
    <inertial>
      <origin xyz="0.00312 0 0.11152" rpy="0 0 0"/>
      <mass value="1.51893"/>
      <inertia ixx="0.00597209" ixy="0" ixz="0.000125138" iyy="0.0059054" iyz="4.3428e-07" izz="0.00570374"/>
    </inertial>
    <visual>
      <origin xyz="-0.005 0 0.105" rpy="0 0 0"/>
      <geometry><sphere radius="0.1"/></geometry>
      <material name="white"/>
    </visual>
    <collision>
      <origin xyz="-0.005 0 0.105" rpy="0 0 0"/>
      <geometry><sphere radius="0.1"/></geometry>
    </collision>
    <visual>
      <origin xyz="0.083 0.035 0.085" rpy="0 0 0"/>
      <geometry><sphere radius="0.016"/></geometry>
      <material name="dark"/>
    </visual>
    <visual>
      <origin xyz="0.083 -0.035 0.085" rpy="0 0 0"/>
      <geometry><sphere radius="0.016"/></geometry>
      <material name="dark"/>
    </visual>
  </link>
  <!-- forehead camera frame (x forward, z up), the robot's eye in the teaching loop -->
  <joint name="CameraTop_joint" type="fixed">
    <parent link="Head"/>
    <child link="CameraTop"/>
    <origin xyz="0.08601 0 0.16284" rpy="0 0 0"/>
  </joint>
  <link name="CameraTop"/>
</robot>
