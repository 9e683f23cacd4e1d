<?xml version='1.0' encoding='utf-8'?>
<robot name="brachiator">
  <link name="world"/>
  <link name="support_arm">
    <inertial>
      <origin xyz="0.5 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.125" iyz="0.0" izz="0.125"/>
    </inertial>
    <visual name="support_arm_visual">
      <geometry>
        <cylinder radius="0.03" length="1.0"/>
      </geometry>
      <origin xyz="0.5 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0"/>
      <material name="support_arm_color">
        <color rgba="0.12 0.47 0.71 1.0"/>
      </material>
    </visual>
    <collision name="support_arm_collision">
      <geometry>
        <cylinder radius="0.03" length="1.0"/>
      </geometry>
      <origin xyz="0.5 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0"/>
    </collision>
  </link>
  <link name="swing_arm">
    <inertial>
      <origin xyz="0.5 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.125" iyz="0.0" izz="0.125"/>
    </inertial>
    <visual name="swing_arm_visual">
      <geometry>
        <cylinder radius="0.03" length="1.0"/>
      </geometry>
      <origin xyz="0.5 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0"/>
      <material name="swing_arm_color">
        <color rgba="0.84 0.15 0.16 1.0"/>
      </material>
    </visual>
    <collision name="swing_arm_collision">
      <geometry>
        <cylinder radius="0.03" length="1.0"/>
      </geometry>
      <origin xyz="0.5 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0"/>
    </collision>
  </link>
  <link name="body">
    <inertial>
      <origin xyz="0.75 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="2.0"/>
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.375" iyz="0.0" izz="0.375"/>
    </inertial>
    <visual name="body_visual">
      <geometry>
        <cylinder radius="0.03" length="1.5"/>
      </geometry>
      <origin xyz="0.75 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0"/>
      <material name="body_color">
        <color rgba="0.17 0.63 0.17 1.0"/>
      </material>
    </visual>
    <collision name="body_collision">
      <geometry>
        <cylinder radius="0.03" length="1.5"/>
      </geometry>
      <origin xyz="0.75 0.0 0.0" rpy="-0.0 1.5707963267948966 0.0"/>
    </collision>
  </link>
  <link name="support_hand">
    <visual name="support_hand_visual">
      <geometry>
        <sphere radius="0.06"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="hand">
        <color rgba="1.0 0.6 0.0 1.0"/>
      </material>
    </visual>
  </link>
  <link name="swing_hand">
    <visual name="swing_hand_visual">
      <geometry>
        <sphere radius="0.06"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="hand">
        <color rgba="1.0 0.6 0.0 1.0"/>
      </material>
    </visual>
  </link>
  <joint name="joint1" type="revolute">
    <parent link="world"/>
    <child link="support_arm"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit effort="0.0" velocity="20.0" lower="-3.141592653589793" upper="3.141592653589793"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <joint name="joint2" type="revolute">
    <parent link="support_arm"/>
    <child link="swing_arm"/>
    <origin xyz="1.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit effort="30.0" velocity="20.0" lower="-3.141592653589793" upper="3.141592653589793"/>
    <dynamics damping="0.1" friction="0.0"/>
  </joint>
  <joint name="joint3" type="revolute">
    <parent link="support_arm"/>
    <child link="body"/>
    <origin xyz="1.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit effort="30.0" velocity="20.0" lower="-3.141592653589793" upper="3.141592653589793"/>
    <dynamics damping="0.4" friction="0.0"/>
  </joint>
  <joint name="support_hand_fixed" type="fixed">
    <parent link="support_arm"/>
    <child link="support_hand"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="swing_hand_fixed" type="fixed">
    <parent link="swing_arm"/>
    <child link="swing_hand"/>
    <origin xyz="1.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
</robot>
