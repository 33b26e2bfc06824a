<?xml version="1.0"?>
<!-- The two-link arm of test_robot.py's TWO_LINK_URDF, written with a macro, a property and an
     argument (the forearm length). -->
<robot name="twolink" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="forearm" default="0.4"/>
  <xacro:property name="quarter_turn" value="${pi / 2}"/>

  <xacro:macro name="joint" params="name type parent child xyz rpy *limit">
    <joint name="${name}" type="${type}">
      <parent link="${parent}"/><child link="${child}"/>
      <origin xyz="${xyz}" rpy="${rpy}"/><axis xyz="0 0 1"/>
      <xacro:insert_block name="limit"/>
    </joint>
  </xacro:macro>

  <link name="base"/><link name="upper"/><link name="fore"/><link name="tool"/>
  <xacro:joint name="shoulder" type="revolute" parent="base" child="upper" xyz="0 0 0.3" rpy="0 0 0">
    <limit lower="-2" upper="2" effort="1" velocity="1"/>
  </xacro:joint>
  <xacro:joint name="elbow" type="continuous" parent="upper" child="fore" xyz="0.5 0 0" rpy="${quarter_turn} 0 0">
    <dynamics damping="0"/>
  </xacro:joint>
  <joint name="flange" type="fixed">
    <parent link="fore"/><child link="tool"/>
    <origin xyz="$(arg forearm) 0 0" rpy="0 0 0"/>
  </joint>
</robot>
