<?xml version="1.0"?>
<!-- ffsr test robot: an anthropomorphic 6R arm (shoulder yaw/pitch, elbow pitch, wrist
     roll/pitch/roll) with a shoulder offset cancelled at the elbow and a small forearm offset, on
     a 120 kg satellite. Written for the spatial qsm tests: the wrist centre passes the
     shoulder axis (a shoulder singularity) on the path of tests/data/anthro6_shoulder.toml. -->
<robot name="anthro6_on_satellite">
  <link name="satellite">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="120.0"/>
      <inertia ixx="12.0" ixy="0" ixz="0" iyy="12.0" iyz="0" izz="10.0"/>
    </inertial>
  </link>
  <link name="column">
    <inertial>
      <origin xyz="0 0 0.1" rpy="0 0 0"/>
      <mass value="6.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.02"/>
    </inertial>
  </link>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 0 0"/>
      <mass value="7.0"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.15" iyz="0" izz="0.15"/>
    </inertial>
  </link>
  <link name="forearm">
    <inertial>
      <origin xyz="0.2 0 0" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.07" iyz="0" izz="0.07"/>
    </inertial>
  </link>
  <link name="wrist_1">
    <inertial>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <mass value="1.2"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/>
    </inertial>
  </link>
  <link name="wrist_2">
    <inertial>
      <origin xyz="0.03 0 0" rpy="0 0 0"/>
      <mass value="0.8"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="wrist_3">
    <inertial>
      <origin xyz="0.02 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.0005" ixy="0" ixz="0" iyy="0.0005" iyz="0" izz="0.0005"/>
    </inertial>
  </link>
  <link name="tool"/>
  <joint name="shoulder_yaw" type="revolute">
    <parent link="satellite"/>
    <child link="column"/>
    <origin xyz="0 0 0.6" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="200" velocity="3.0"/>
  </joint>
  <joint name="shoulder_pitch" type="revolute">
    <parent link="column"/>
    <child link="upper_arm"/>
    <origin xyz="0 0.12 0.2" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="200" velocity="3.0"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0.5 -0.12 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="200" velocity="3.0"/>
  </joint>
  <joint name="wrist_roll" type="revolute">
    <parent link="forearm"/>
    <child link="wrist_1"/>
    <origin xyz="0.45 0 0.03" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="200" velocity="3.0"/>
  </joint>
  <joint name="wrist_pitch" type="revolute">
    <parent link="wrist_1"/>
    <child link="wrist_2"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="200" velocity="3.0"/>
  </joint>
  <joint name="tool_roll" type="revolute">
    <parent link="wrist_2"/>
    <child link="wrist_3"/>
    <origin xyz="0.06 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-6.2832" upper="6.2832" effort="200" velocity="3.0"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <parent link="wrist_3"/>
    <child link="tool"/>
    <origin xyz="0.08 0 0" rpy="0 0 0"/>
  </joint>
</robot>
