<robot name="paper-planar">
  <link name="base"><inertial><mass value="500"/><origin xyz="0 0 0"/>
    <inertia ixx="31.25" ixy="0" ixz="0" iyy="31.25" iyz="0" izz="62.5"/></inertial></link>
  <link name="l1"><inertial><mass value="100"/><origin xyz="2.5 0 0"/>
    <inertia ixx="0" ixy="0" ixz="0" iyy="208.33333333333334" iyz="0" izz="208.33333333333334"/></inertial></link>
  <link name="l2"><inertial><mass value="120"/><origin xyz="3 0 0"/>
    <inertia ixx="0" ixy="0" ixz="0" iyy="360" iyz="0" izz="360"/></inertial></link>
  <link name="l3"><inertial><mass value="150"/><origin xyz="3.5 0 0"/>
    <inertia ixx="0" ixy="0" ixz="0" iyy="612.5" iyz="0" izz="612.5"/></inertial></link>
  <link name="ee"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-3.2" upper="3.2" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="5 0 0"/><axis xyz="0 0 1"/><limit lower="-3.2" upper="3.2" effort="1" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="6 0 0"/><axis xyz="0 0 1"/><limit lower="-3.2" upper="3.2" effort="1" velocity="1"/></joint>
  <joint name="tip" type="fixed"><parent link="l3"/><child link="ee"/><origin xyz="7 0 0"/></joint>
</robot>
