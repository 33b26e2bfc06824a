<?xml version="1.0"?>
<!--
  Universal Robots UR5 (CB series), kinematics only.

  Numbers: Universal Robots, "Parameters for calculations of kinematics and dynamics", standard DH
  d1 = 0.089159, a2 = -0.425, a3 = -0.39225, d4 = 0.10915, d5 = 0.09465, d6 = 0.0823 (metres),
  alpha = [90, 0, 0, 90, -90, 0] degrees.

  Layout: the one of Universal Robots' ur_description (ROS 2) with its default kinematics, where
  joint i sits at DH frame i-1 moved by d_i, so its origin in the previous link is
  Tx(a_{i-1}) Rx(alpha_{i-1}) Tz(d_i):
    shoulder_pan   xyz = (0, 0, d1)
    shoulder_lift  rpy = (pi/2, 0, 0)
    elbow          xyz = (a2, 0, 0)
    wrist_1        xyz = (a3, 0, d4)
    wrist_2        xyz = Rx(pi/2) (0, 0, d5) = (0, -d5, 0),  rpy = (pi/2, 0, 0)
    wrist_3        xyz = Rx(-pi/2) (0, 0, d6) = (0, d6, 0),  rpy = (pi/2, pi, pi), which is Rx(-pi/2)
  ur_description's file carries calibration residues (z offsets of about -2e-11 m, a roll of
  1.570796326589793 and pi/2 rounded to 1.570796327); they are written here at full precision so
  that the file equals the DH table exactly.

  Frames: base_link_inertia is DH frame 0 (base_link turned by pi about z, as in ur_description),
  wrist_3_link and tool0 are DH frame 6 (the flange -> tool0 rotations cancel), flange has its x
  axis along the tool axis (ROS convention). base (a leaf) is the controller's base frame,
  world -> base_link is an example table mount.

  Limits: ur_description's joint_limits.yaml for the UR5 (elbow +-pi, the others +-2pi).
-->
<robot name="ur5">
  <link name="world"/>
  <link name="base_link"/>
  <link name="base_link_inertia"/>
  <link name="shoulder_link"/>
  <link name="upper_arm_link"/>
  <link name="forearm_link"/>
  <link name="wrist_1_link"/>
  <link name="wrist_2_link"/>
  <link name="wrist_3_link"/>
  <link name="flange"/>
  <link name="tool0"/>
  <link name="base"/>

  <joint name="world_joint" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0.25 -0.4 0.72" rpy="0 0 0.5"/>
  </joint>
  <joint name="base_link-base_link_inertia" type="fixed">
    <parent link="base_link"/>
    <child link="base_link_inertia"/>
    <origin xyz="0 0 0" rpy="0 0 3.141592653589793"/>
  </joint>
  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link_inertia"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.089159" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150.0" velocity="3.141592653589793"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="150.0" velocity="3.141592653589793"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.425 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150.0" velocity="3.141592653589793"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.39225 0 0.10915" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 -0.09465 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0.0823 0" rpy="1.5707963267948966 3.141592653589793 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="28.0" velocity="3.141592653589793"/>
    <dynamics damping="0" friction="0"/>
  </joint>
  <joint name="wrist_3-flange" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 -1.5707963267948966 -1.5707963267948966"/>
  </joint>
  <joint name="flange-tool0" type="fixed">
    <parent link="flange"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/>
  </joint>
  <joint name="base_link-base_fixed_joint" type="fixed">
    <parent link="base_link"/>
    <child link="base"/>
    <origin xyz="0 0 0" rpy="0 0 3.141592653589793"/>
  </joint>
</robot>
