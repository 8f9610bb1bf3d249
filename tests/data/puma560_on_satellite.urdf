<?xml version="1.0"?>
<!-- ffsr test robot: a PUMA-560-like 6R arm (Craig's modified DH: a2 = 0.4318 m, d3 = 0.15 m
     shoulder offset, a3 = 0.0203 m, d4 = 0.4318 m, spherical wrist, 0.1 m tool) on an 80 kg
     satellite, 0.5 m above the satellite's centre of mass. Written for the spatial sweep tests
     (tests/cli/spatial_sweep.rs): q5 = 0 is its wrist singularity. -->
<robot name="puma560_on_satellite">
  <link name="sat">
    <inertial>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <mass value="80"/>
    <inertia ixx="8" ixy="0" ixz="0" iyy="8.8" iyz="0" izz="7.2"/>
    </inertial>
  </link>
  <link name="l1">
    <inertial>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <mass value="10"/>
    <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/>
    </inertial>
  </link>
  <joint name="j1" type="revolute">
    <parent link="sat"/>
    <child link="l1"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="1000" velocity="3"/>
  </joint>
  <link name="l2">
    <inertial>
    <origin xyz="0.2159 0 0.075" rpy="0 0 0"/>
    <mass value="17"/>
    <inertia ixx="0.17" ixy="0" ixz="0" iyy="0.17" iyz="0" izz="0.17"/>
    </inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="l1"/>
    <child link="l2"/>
    <origin xyz="0 0 0" rpy="-1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="1000" velocity="3"/>
  </joint>
  <link name="l3">
    <inertial>
    <origin xyz="0.01015 0.2159 1.32201e-17" rpy="0 0 0"/>
    <mass value="4.8"/>
    <inertia ixx="0.048" ixy="0" ixz="0" iyy="0.048" iyz="0" izz="0.048"/>
    </inertial>
  </link>
  <joint name="j3" type="revolute">
    <parent link="l2"/>
    <child link="l3"/>
    <origin xyz="0.4318 0 0.15" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="1000" velocity="3"/>
  </joint>
  <link name="l4">
    <inertial>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <mass value="0.8"/>
    <inertia ixx="0.008" ixy="0" ixz="0" iyy="0.008" iyz="0" izz="0.008"/>
    </inertial>
  </link>
  <joint name="j4" type="revolute">
    <parent link="l3"/>
    <child link="l4"/>
    <origin xyz="0.0203 0.4318 2.64401e-17" rpy="-1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="1000" velocity="3"/>
  </joint>
  <link name="l5">
    <inertial>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <mass value="0.3"/>
    <inertia ixx="0.003" ixy="0" ixz="0" iyy="0.003" iyz="0" izz="0.003"/>
    </inertial>
  </link>
  <joint name="j5" type="revolute">
    <parent link="l4"/>
    <child link="l5"/>
    <origin xyz="0 0 0" rpy="1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="1000" velocity="3"/>
  </joint>
  <link name="l6">
    <inertial>
    <origin xyz="0 0 0.05" rpy="0 0 0"/>
    <mass value="0.1"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="j6" type="revolute">
    <parent link="l5"/>
    <child link="l6"/>
    <origin xyz="0 0 0" rpy="-1.5708 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.2832" upper="6.2832" effort="1000" velocity="3"/>
  </joint>
  <link name="tool"/>
  <joint name="tool_fix" type="fixed">
    <parent link="l6"/>
    <child link="tool"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/>
  </joint>
</robot>
