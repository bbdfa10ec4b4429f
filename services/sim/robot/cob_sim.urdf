<?xml version="1.0"?>
<!-- Care-O-bot-like robot: omnidirectional base (0.6 m), torso, tray, sensor head at 1.4 m looking back-down, a kuka_iiwa arm mounted over the back with a two-finger parallel gripper (prismatic fingers, 0.12 m open). Meshes: pybullet_data/kuka_iiwa (resolved at load). -->
<robot name="cob_sim">
<link name="base_link"><inertial><mass value="0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><origin xyz="0 0 0.175"/><geometry><cylinder radius="0.3" length="0.35"/></geometry><material name="b"><color rgba="0.3 0.3 0.35 1"/></material></visual>
    <collision><origin xyz="0 0 0.175"/><geometry><cylinder radius="0.3" length="0.35"/></geometry></collision></link>
<link name="torso"><inertial><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial><visual><origin xyz="0 0 0.45"/><geometry><box size="0.22 0.34 0.9"/></geometry><material name="m"><color rgba="0.6 0.6 0.6 1"/></material></visual>
    <collision><origin xyz="0 0 0.45"/><geometry><box size="0.22 0.34 0.9"/></geometry></collision></link>
<joint name="torso_joint" type="fixed"><parent link="base_link"/><child link="torso"/><origin xyz="0.16 0 0.35" rpy="0 0 0"/></joint>
<link name="head"><inertial><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial><visual><origin xyz="-0.02 0 0.13"/><geometry><box size="0.16 0.26 0.16"/></geometry><material name="m"><color rgba="0.6 0.6 0.6 1"/></material></visual>
    <collision><origin xyz="-0.02 0 0.13"/><geometry><box size="0.16 0.26 0.16"/></geometry></collision></link>
<joint name="head_joint" type="fixed"><parent link="torso"/><child link="head"/><origin xyz="0 0 0.9" rpy="0 0 0"/></joint>
<link name="sensor"><inertial><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
<joint name="sensor_joint" type="fixed"><parent link="head"/><child link="sensor"/><origin xyz="-0.08 0 0.15" rpy="0 0.610865 3.14159265"/></joint>
<link name="tray"><inertial><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial><visual><origin xyz="0 0 0"/><geometry><box size="0.22 0.34 0.02"/></geometry><material name="m"><color rgba="0.8 0.8 0.8 1"/></material></visual>
    <collision><origin xyz="0 0 0"/><geometry><box size="0.22 0.34 0.02"/></geometry></collision></link>
<joint name="tray_joint" type="fixed"><parent link="torso"/><child link="tray"/><origin xyz="0.18 0 0.45" rpy="0 0 0"/></joint>
<link name="arm_mount"><inertial><mass value="1.0"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial><visual><origin xyz="0 0 0.10000000000000003"/><geometry><box size="0.2 0.2 0.20000000000000007"/></geometry><material name="m"><color rgba="0.6 0.6 0.6 1"/></material></visual>
    <collision><origin xyz="0 0 0.10000000000000003"/><geometry><box size="0.2 0.2 0.20000000000000007"/></geometry></collision></link>
<joint name="arm_mount_joint" type="fixed"><parent link="base_link"/><child link="arm_mount"/><origin xyz="-0.1 0 0.35" rpy="0 0 0"/></joint>
<link name="lbr_iiwa_link_0"><inertial><mass value="0.1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><geometry><mesh filename="pybullet_data/kuka_iiwa/meshes/link_0.obj"/></geometry><material name="o"><color rgba="1 0.45 0.1 1"/></material></visual>
    <collision><geometry><mesh filename="pybullet_data/kuka_iiwa/meshes/link_0.obj"/></geometry></collision></link>
<link name="lbr_iiwa_link_1"><inertial><mass value="4"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><geometry><mesh filename="pybullet_data/kuka_iiwa/meshes/link_1.obj"/></geometry><material name="o"><color rgba="1 0.45 0.1 1"/></material></visual>
    <collision><geometry><mesh filename="pybullet_data/kuka_iiwa/meshes/link_1.obj"/></geometry></collision></link>
<link name="lbr_iiwa_link_2"><inertial><mass value="4"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><geometry><mesh filename="pybullet_data/kuka_iiwa/meshes/link_2.obj"/></geometry><material name="o"><color rgba="1 0.45 0.1 1"/></material></visual>
    <collision><geometry><mesh filename="pybullet_data/kuka_iiwa/meshes/link_2.obj"/></geometry></collision></link>
<link name="lbr_iiwa_link_3"><inertial><mass value="3"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><geometry><mesh filename="pybullet_data/kuka_iiwa/meshes/link_3.obj"/></geometry><material name="o"><color rgba="1 0.45 0.1 1"/></material></visual>
    <collision><geometry><mesh filename="pybullet_data/kuka_iiwa/meshes/link_3.obj"/></geometry></collision></link>
<link name="lbr_iiwa_link_4"><inertial><mass value="2.7"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><geometry><mesh filename="pybullet_data/kuka_iiwa/meshes/link_4.obj"/></geometry><material name="o"><color rgba="1 0.45 0.1 1"/></material></visual>
    <collision><geometry><mesh filename="pybullet_data/kuka_iiwa/meshes/link_4.obj"/></geometry></collision></link>
<link name="lbr_iiwa_link_5"><inertial><mass value="1.7"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><geometry><mesh filename="pybullet_data/kuka_iiwa/meshes/link_5.obj"/></geometry><material name="o"><color rgba="1 0.45 0.1 1"/></material></visual>
    <collision><geometry><mesh filename="pybullet_data/kuka_iiwa/meshes/link_5.obj"/></geometry></collision></link>
<link name="lbr_iiwa_link_6"><inertial><mass value="1.8"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><geometry><mesh filename="pybullet_data/kuka_iiwa/meshes/link_6.obj"/></geometry><material name="o"><color rgba="1 0.45 0.1 1"/></material></visual>
    <collision><geometry><mesh filename="pybullet_data/kuka_iiwa/meshes/link_6.obj"/></geometry></collision></link>
<link name="lbr_iiwa_link_7"><inertial><mass value="0.3"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><geometry><mesh filename="pybullet_data/kuka_iiwa/meshes/link_7.obj"/></geometry><material name="o"><color rgba="1 0.45 0.1 1"/></material></visual>
    <collision><geometry><mesh filename="pybullet_data/kuka_iiwa/meshes/link_7.obj"/></geometry></collision></link>
<joint name="arm_mount_to_arm" type="fixed"><parent link="arm_mount"/><child link="lbr_iiwa_link_0"/><origin xyz="0 0 0.20000000000000007" rpy="0 0 3.14159265"/></joint>
<joint name="lbr_iiwa_joint_1" type="revolute">
    <parent link="lbr_iiwa_link_0"/>
    <child link="lbr_iiwa_link_1"/>
    <origin rpy="0 0 0" xyz="0 0 0.1575"/>
    <axis xyz="0 0 1"/>
    <limit effort="300" lower="-2.96705972839" upper="2.96705972839" velocity="10"/>
  </joint>
<joint name="lbr_iiwa_joint_2" type="revolute">
    <parent link="lbr_iiwa_link_1"/>
    <child link="lbr_iiwa_link_2"/>
    <origin rpy="1.57079632679   0 3.14159265359" xyz="0 0 0.2025"/>
    <axis xyz="0 0 1"/>
    <limit effort="300" lower="-2.09439510239" upper="2.09439510239" velocity="10"/>
  </joint>
<joint name="lbr_iiwa_joint_3" type="revolute">
    <parent link="lbr_iiwa_link_2"/>
    <child link="lbr_iiwa_link_3"/>
    <origin rpy="1.57079632679 0 3.14159265359" xyz="0 0.2045 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="300" lower="-2.96705972839" upper="2.96705972839" velocity="10"/>
  </joint>
<joint name="lbr_iiwa_joint_4" type="revolute">
    <parent link="lbr_iiwa_link_3"/>
    <child link="lbr_iiwa_link_4"/>
    <origin rpy="1.57079632679 0 0" xyz="0 0 0.2155"/>
    <axis xyz="0 0 1"/>
    <limit effort="300" lower="-2.09439510239" upper="2.09439510239" velocity="10"/>
  </joint>
<joint name="lbr_iiwa_joint_5" type="revolute">
    <parent link="lbr_iiwa_link_4"/>
    <child link="lbr_iiwa_link_5"/>
    <origin rpy="-1.57079632679 3.14159265359 0" xyz="0 0.1845 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="300" lower="-2.96705972839" upper="2.96705972839" velocity="10"/>
  </joint>
<joint name="lbr_iiwa_joint_6" type="revolute">
    <parent link="lbr_iiwa_link_5"/>
    <child link="lbr_iiwa_link_6"/>
    <origin rpy="1.57079632679 0 0" xyz="0 0 0.2155"/>
    <axis xyz="0 0 1"/>
    <limit effort="300" lower="-2.09439510239" upper="2.09439510239" velocity="10"/>
  </joint>
<joint name="lbr_iiwa_joint_7" type="revolute">
    <parent link="lbr_iiwa_link_6"/>
    <child link="lbr_iiwa_link_7"/>
    <origin rpy="-1.57079632679 3.14159265359 0" xyz="0 0.081 0"/>
    <axis xyz="0 0 1"/>
    <limit effort="300" lower="-3.05432619099" upper="3.05432619099" velocity="10"/>
  </joint>
<link name="hand"><inertial><mass value="0.3"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial><visual><origin xyz="0 0 0.03"/><geometry><cylinder radius="0.04" length="0.06"/></geometry></visual>
    <collision><origin xyz="0 0 0.03"/><geometry><cylinder radius="0.04" length="0.06"/></geometry></collision></link>
<joint name="hand_joint" type="fixed"><parent link="lbr_iiwa_link_7"/><child link="hand"/><origin xyz="0 0 0.045" rpy="0 0 0"/></joint>
<link name="finger_left"><inertial><mass value="0.05"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial><visual><origin xyz="0 0 0.04"/><geometry><box size="0.02 0.012 0.08"/></geometry><material name="m"><color rgba="0.2 0.2 0.2 1"/></material></visual>
    <collision><origin xyz="0 0 0.04"/><geometry><box size="0.02 0.012 0.08"/></geometry></collision></link>
<joint name="finger_left_joint" type="prismatic"><parent link="hand"/><child link="finger_left"/><origin xyz="0 0.066 0.06" rpy="0 0 0"/><axis xyz="0 -1 0"/><limit effort="40" lower="0" upper="0.06" velocity="0.2"/></joint>
<link name="finger_right"><inertial><mass value="0.05"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial><visual><origin xyz="0 0 0.04"/><geometry><box size="0.02 0.012 0.08"/></geometry><material name="m"><color rgba="0.2 0.2 0.2 1"/></material></visual>
    <collision><origin xyz="0 0 0.04"/><geometry><box size="0.02 0.012 0.08"/></geometry></collision></link>
<joint name="finger_right_joint" type="prismatic"><parent link="hand"/><child link="finger_right"/><origin xyz="0 -0.066 0.06" rpy="0 0 0"/><axis xyz="0 1 0"/><limit effort="40" lower="0" upper="0.06" velocity="0.2"/></joint>
<link name="gripper_frame"><inertial><mass value="0.01"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
<joint name="gripper_frame_joint" type="fixed"><parent link="hand"/><child link="gripper_frame"/><origin xyz="0 0 0.115" rpy="0 0 0"/></joint>
</robot>
