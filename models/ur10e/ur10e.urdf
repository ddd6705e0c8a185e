<?xml version="1.0"?>
<!-- UR10e arm: UR's published DH kinematics, link masses, centres of mass and inertias, the joint limits of
     ur_description, primitive geometry, and the flange and tool0 frames (tool0 +z = approach axis).
     Sources and frame conventions: models/README.md. The MJCF next to it is generated from this file. -->
<robot name="ur10e">
  <material name="ur_grey">
    <color rgba="0.75 0.76 0.78 1"/>
  </material>
  <material name="ur_blue">
    <color rgba="0.26 0.47 0.68 1"/>
  </material>
  <material name="ur_dark">
    <color rgba="0.16 0.16 0.17 1"/>
  </material>

  <!-- base_link is the mounting frame; base_link_inertia is turned by pi about z as in ur_description, so that
       the chain below it follows UR's DH frames (the controller's "base" frame). -->
  <link name="base_link"/>
  <joint name="base_link-base_link_inertia" type="fixed">
    <parent link="base_link"/>
    <child link="base_link_inertia"/>
    <origin xyz="0 0 0" rpy="0 0 3.141592653589793"/>
  </joint>
  <link name="base_link_inertia">
    <inertial>
      <!-- ur_description's placeholder base mass (the base does not move); a solid cylinder's inertia. -->
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <mass value="4.0"/>
      <inertia ixx="0.012358" ixy="0" ixz="0" iyy="0.012358" iyz="0" izz="0.01805"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.095" length="0.1"/>
      </geometry>
      <material name="ur_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.05" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.095" length="0.1"/>
      </geometry>
    </collision>
  </link>

  <joint name="shoulder_pan_joint" type="revolute">
    <parent link="base_link_inertia"/>
    <child link="shoulder_link"/>
    <origin xyz="0 0 0.1807" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="330" velocity="2.0943951023931953"/>
  </joint>
  <link name="shoulder_link">
    <inertial>
      <!-- UR DH frame 1 = this frame turned by rpy (pi/2, 0, 0); the tensor is about the centre of mass. -->
      <origin xyz="0.021 -0.027 0" rpy="1.5707963267948966 0 0"/>
      <mass value="7.369"/>
      <inertia ixx="0.03408" ixy="0.00002" ixz="-0.00425" iyy="0.03529" iyz="0.00008" izz="0.02156"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0025" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.075" length="0.155"/>
      </geometry>
      <material name="ur_grey"/>
    </visual>
    <visual>
      <origin xyz="0 -0.0225 0" rpy="1.5707963267948966 0 0"/>
      <geometry>
        <cylinder radius="0.075" length="0.195"/>
      </geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0025" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.075" length="0.155"/>
      </geometry>
    </collision>
    <collision>
      <origin xyz="0 -0.0225 0" rpy="1.5707963267948966 0 0"/>
      <geometry>
        <cylinder radius="0.075" length="0.195"/>
      </geometry>
    </collision>
  </link>

  <joint name="shoulder_lift_joint" type="revolute">
    <parent link="shoulder_link"/>
    <child link="upper_arm_link"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="330" velocity="2.0943951023931953"/>
  </joint>
  <link name="upper_arm_link">
    <inertial>
      <!-- UR DH frame 2 sits at the elbow with this frame's axes: centre (0.38, 0, 0.158) + a2 along x. -->
      <origin xyz="-0.2327 0 0.158" rpy="0 0 0"/>
      <mass value="13.051"/>
      <inertia ixx="0.02814" ixy="0.00005" ixz="-0.01561" iyy="0.77068" iyz="0.00002" izz="0.76943"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.175" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.075" length="0.13"/>
      </geometry>
      <material name="ur_grey"/>
    </visual>
    <visual>
      <origin xyz="-0.30635 0 0.176" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.06" length="0.6127"/>
      </geometry>
      <material name="ur_grey"/>
    </visual>
    <visual>
      <origin xyz="-0.6127 0 0.105" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.065" length="0.2"/>
      </geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.175" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.075" length="0.13"/>
      </geometry>
    </collision>
    <collision>
      <origin xyz="-0.30635 0 0.176" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.06" length="0.6127"/>
      </geometry>
    </collision>
    <collision>
      <origin xyz="-0.6127 0 0.105" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.065" length="0.2"/>
      </geometry>
    </collision>
  </link>

  <joint name="elbow_joint" type="revolute">
    <parent link="upper_arm_link"/>
    <child link="forearm_link"/>
    <origin xyz="-0.6127 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="150" velocity="3.141592653589793"/>
  </joint>
  <link name="forearm_link">
    <inertial>
      <!-- UR DH frame 3 sits at wrist 1 with this frame's axes: centre (0.24, 0, 0.068) + a3 along x. -->
      <origin xyz="-0.33155 0 0.068" rpy="0 0 0"/>
      <mass value="3.989"/>
      <inertia ixx="0.01014" ixy="0.00008" ixz="0.00916" iyy="0.30928" iyz="0" izz="0.30646"/>
    </inertial>
    <visual>
      <origin xyz="-0.285775 0 0.0393" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.57155"/>
      </geometry>
      <material name="ur_grey"/>
    </visual>
    <visual>
      <origin xyz="-0.57155 0 0.045" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.09"/>
      </geometry>
      <material name="ur_grey"/>
    </visual>
    <collision>
      <origin xyz="-0.285775 0 0.0393" rpy="0 1.5707963267948966 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.57155"/>
      </geometry>
    </collision>
    <collision>
      <origin xyz="-0.57155 0 0.045" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.09"/>
      </geometry>
    </collision>
  </link>

  <joint name="wrist_1_joint" type="revolute">
    <parent link="forearm_link"/>
    <child link="wrist_1_link"/>
    <origin xyz="-0.57155 0 0.17415" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="56" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_1_link">
    <inertial>
      <!-- UR DH frame 4 = this frame turned by rpy (pi/2, 0, 0). -->
      <origin xyz="0 -0.018 0.007" rpy="1.5707963267948966 0 0"/>
      <mass value="2.1"/>
      <inertia ixx="0.00296" ixy="-0.00001" ixz="0" iyy="0.00222" iyz="-0.00024" izz="0.00258"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.0195" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.129"/>
      </geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0195" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.129"/>
      </geometry>
    </collision>
  </link>

  <joint name="wrist_2_joint" type="revolute">
    <parent link="wrist_1_link"/>
    <child link="wrist_2_link"/>
    <origin xyz="0 -0.11985 0" rpy="1.5707963267948966 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="56" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_2_link">
    <inertial>
      <!-- UR DH frame 5 = this frame turned by rpy (-pi/2, 0, 0). -->
      <origin xyz="0 0.018 -0.007" rpy="-1.5707963267948966 0 0"/>
      <mass value="1.98"/>
      <inertia ixx="0.00296" ixy="-0.00001" ixz="0" iyy="0.00222" iyz="0.00024" izz="0.00258"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.12"/>
      </geometry>
      <material name="ur_blue"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.12"/>
      </geometry>
    </collision>
  </link>

  <joint name="wrist_3_joint" type="revolute">
    <parent link="wrist_2_link"/>
    <child link="wrist_3_link"/>
    <origin xyz="0 0.11655 0" rpy="1.5707963267948966 3.141592653589793 3.141592653589793"/>
    <axis xyz="0 0 1"/>
    <limit lower="-6.283185307179586" upper="6.283185307179586" effort="56" velocity="3.141592653589793"/>
  </joint>
  <link name="wrist_3_link">
    <inertial>
      <!-- UR DH frame 6 is this frame (the flange face, z along the approach axis). -->
      <origin xyz="0 0 -0.026" rpy="0 0 0"/>
      <mass value="0.615"/>
      <inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.00041" iyz="0" izz="0.00034"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.04075" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.0615"/>
      </geometry>
      <material name="ur_grey"/>
    </visual>
    <visual>
      <origin xyz="0 0 -0.005" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.0315" length="0.01"/>
      </geometry>
      <material name="ur_dark"/>
    </visual>
    <collision>
      <origin xyz="0 0 -0.0355" rpy="0 0 0"/>
      <geometry>
        <cylinder radius="0.045" length="0.072"/>
      </geometry>
    </collision>
  </link>

  <!-- The flange (ROS-Industrial convention, x along the approach axis) and tool0 (z along it), as in
       ur_description; tool0 coincides with UR's DH frame 6 and the controller's tool flange frame. -->
  <joint name="wrist_3-flange" type="fixed">
    <parent link="wrist_3_link"/>
    <child link="flange"/>
    <origin xyz="0 0 0" rpy="0 -1.5707963267948966 -1.5707963267948966"/>
  </joint>
  <link name="flange"/>
  <joint name="flange-tool0" type="fixed">
    <parent link="flange"/>
    <child link="tool0"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/>
  </joint>
  <link name="tool0"/>
</robot>
