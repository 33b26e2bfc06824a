<?xml version="1.0"?>
<!-- prismatic, continuous and revolute joints with fixed joints between them -->
<robot name="mixed">
  <link name="world"/><link name="base"/><link name="slider"/><link name="turret"/>
  <link name="arm"/><link name="flange"/><link name="tool"/>
  <joint name="mount" type="fixed"><parent link="world"/><child link="base"/>
    <origin xyz="0.1 -0.2 0.7" rpy="0 0 0.5"/></joint>
  <joint name="rail" type="prismatic"><parent link="base"/><child link="slider"/>
    <axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="spin" type="continuous"><parent link="slider"/><child link="turret"/>
    <origin xyz="0 0 0.2"/><axis xyz="0 0 2"/></joint>
  <joint name="lift" type="revolute"><parent link="turret"/><child link="arm"/>
    <origin xyz="0 0 0.3" rpy="1.5707963267948966 0 0"/><axis xyz="0 1 1"/>
    <limit lower="-2" upper="2" effort="1" velocity="1"/></joint>
  <joint name="wrist" type="revolute"><parent link="arm"/><child link="flange"/>
    <origin xyz="0.4 0 0" rpy="0 -1.5707963267948966 0"/><axis xyz="0 0 1"/>
    <limit lower="-inf" upper="inf" effort="1" velocity="1"/></joint>
  <joint name="tcp" type="fixed"><parent link="flange"/><child link="tool"/>
    <origin xyz="0 0 0.1"/></joint>
</robot>
