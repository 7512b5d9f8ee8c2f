<?xml version="1.0"?>
<!-- A planar two-link arm for the tools chapter: shoulder and elbow about z, links along x.
     Upper arm l1 = 0.5 m, 2.0 kg; forearm l2 = 0.4 m, 1.0 kg; uniform rods of radius 0.025 m.
     Gravity acts along -y in the tools chapter, so the arm moves in the vertical x-y plane. -->
<robot name="two_link_arm">
  <material name="steel"><color rgba="0.55 0.6 0.68 1"/></material>
  <material name="orange"><color rgba="0.95 0.55 0.15 1"/></material>
  <link name="base">
    <!-- (nearly) massless: without an inertial block DART's loader gives a link 1 kg -->
    <inertial><mass value="1e-9"/><inertia ixx="1e-12" iyy="1e-12" izz="1e-12" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><cylinder radius="0.06" length="0.08"/></geometry><material name="steel"/></visual>
  </link>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.25 0 0"/>
      <mass value="2.0"/>
      <!-- rod about its centre: m l^2 / 12 = 0.041667 -->
      <inertia ixx="0.000625" iyy="0.041667" izz="0.041667" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0.25 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.025" length="0.5"/></geometry>
      <material name="steel"/>
    </visual>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0.2 0 0"/>
      <mass value="1.0"/>
      <!-- rod about its centre: m l^2 / 12 = 0.013333 -->
      <inertia ixx="0.0003125" iyy="0.013333" izz="0.013333" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <visual>
      <origin xyz="0.2 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.02" length="0.4"/></geometry>
      <material name="orange"/>
    </visual>
  </link>
  <link name="hand">
    <!-- (nearly) massless: without an inertial block DART's loader gives a link 1 kg -->
    <inertial><mass value="1e-9"/><inertia ixx="1e-12" iyy="1e-12" izz="1e-12" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><sphere radius="0.035"/></geometry><material name="orange"/></visual>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper_arm"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.3" upper="6.3" effort="200" velocity="20"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/><child link="forearm"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-6.3" upper="6.3" effort="200" velocity="20"/>
  </joint>
  <joint name="wrist" type="fixed">
    <parent link="forearm"/><child link="hand"/>
    <origin xyz="0.4 0 0"/>
  </joint>
</robot>
