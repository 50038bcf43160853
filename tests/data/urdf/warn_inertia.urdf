<?xml version="1.0"?>
<!-- physically questionable but loadable data, as vendors ship it:
     l1 breaks the triangle inequality (0.001 + 0.002 < 0.01), l2 is a point mass
     (zero inertia: only semi-definite), l3 has zero mass, j3's axis is not quite a unit vector. -->
<robot name="warn">
  <link name="base"/>
  <joint name="j1" type="continuous"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/></joint>
  <link name="l1"><inertial><mass value="1"/><inertia ixx="0.001" iyy="0.002" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j2" type="continuous"><parent link="l1"/><child link="l2"/><origin xyz="0.3 0 0"/><axis xyz="0 1 0"/></joint>
  <link name="l2"><inertial><origin xyz="0.1 0 0"/><mass value="0.5"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j3" type="continuous"><parent link="l2"/><child link="l3"/><origin xyz="0.2 0 0"/><axis xyz="0 1.0001 0"/></joint>
  <link name="l3"><inertial><mass value="0"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
</robot>
