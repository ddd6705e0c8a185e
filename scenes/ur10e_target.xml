<!-- pvsim's scene: a UR10e on a pedestal above a table, the planar textured target of docs/cases.md
     lying on the table, named lights (key, fill, spot), the headlight off, and an outside camera for videos. -->
<mujoco model="pvsim_ur10e_target">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" gravity="0 0 -9.81" integrator="implicit"/>
  <statistic extent="2" center="0.5 0 -0.2"/>

  <visual>
    <!-- The off-screen buffer matches the default camera; pvsim grows it only when asked to. -->
    <global offwidth="320" offheight="240"/>
    <!-- Round geoms (the arm's capsules and cylinders, the pedestal) on 16 slices x 8 stacks
         instead of MuJoCo's 28 x 16: they were half the outside video view's cost (2.1 -> 1.2 ms a
         frame on llvmpipe). The wrist camera sees one only from far starts (the pedestal, from
         thesis-2's), where the servo's outcomes stayed the same
         (docs/rendering.md#round-geoms-on-16-slices-and-8-stacks). -->
    <quality offsamples="0" shadowsize="2048" numslices="16" numstacks="8"/>
    <!-- znear and zfar are relative to statistic/extent: 0.01·2 m and 5·2 m. -->
    <map znear="0.01" zfar="5"/>
    <headlight active="0" ambient="0 0 0" diffuse="0 0 0" specular="0 0 0"/>
  </visual>

  <asset>
    <!-- The target's texture: authored flat, replaced by the spec's `target.texture` at load. -->
    <texture name="target" type="2d" builtin="flat" width="480" height="344" rgb1="0.5 0.5 0.5"/>
    <material name="target" texture="target" texrepeat="1 1" specular="0" shininess="0" reflectance="0"/>
    <texture name="floor" type="2d" builtin="checker" width="256" height="256" rgb1="0.35 0.35 0.38"
             rgb2="0.3 0.3 0.33"/>
    <material name="floor" texture="floor" texrepeat="8 8" specular="0" reflectance="0"/>
    <material name="table" rgba="0.45 0.42 0.38 1" specular="0"/>
    <material name="pedestal" rgba="0.25 0.25 0.27 1" specular="0.1"/>
  </asset>

  <include file="../models/ur10e/ur10e.xml"/>

  <worldbody>
    <!-- Lights: the key light (directional, above), a dimmer fill light, and a spot that the
         lighting presets move and brighten. MuJoCo's fixed-function lighting clamps the summed light at 1
         before it multiplies the texture, so the nominal sum on the target (0.10 + 0.52·0.98 + 0.10·0.82
         ≈ 0.69) leaves headroom for the thesis variation (key ×1.3 plus the spot, ≤ 1). -->
    <light name="key" directional="true" pos="0.6 0.4 2.0" dir="0 -0.2 -1" diffuse="0.52 0.52 0.52"
           ambient="0.1 0.1 0.1" specular="0 0 0" castshadow="false"/>
    <light name="fill" directional="true" pos="1.5 -1 1.5" dir="-0.5 0.5 -1" diffuse="0.1 0.1 0.1"
           specular="0 0 0" castshadow="false"/>
    <light name="spot" pos="0.6 0 0.6" dir="0 0 -1" diffuse="0 0 0" specular="0 0 0" cutoff="25"
           exponent="10" attenuation="1 0 0" castshadow="false"/>

    <geom name="floor" type="plane" pos="0 0 -1.25" size="4 4 0.1" material="floor"/>
    <geom name="pedestal" type="cylinder" pos="0 0 -0.625" size="0.12 0.625" material="pedestal"/>
    <geom name="table" type="box" pos="0.7 0 -0.875" size="0.5 0.6 0.375" material="table"/>

    <!-- The target frame follows docs/conventions.md#frames for c*To = [I | (0, 0, Z*)]: x along the
         texture's width, y down its rows, z into the table. The visible plane's own z points up,
         towards the camera. Its place and heading were searched so that the desired pose and the three
         start poses of docs/cases.md are reached with joint margin, no collision and manipulability
         of at least 0.1. -->
    <body name="target" pos="0.6 0 -0.499" xyaxes="-1 0 0 0 1 0">
      <geom name="target" type="plane" size="0.3 0.215 0.001" xyaxes="1 0 0 0 -1 0" material="target"
            contype="0" conaffinity="0"/>
    </body>

    <!-- The occluder of the moving-shadow lighting preset: a mocap body that the preset flies through the
         key light's path, so that its shadow crosses the target while the box stays out of the wrist
         camera's view and the arm's way. Parked below the floor (hidden) otherwise; it never collides. -->
    <body name="occluder" mocap="true" pos="0.6 0.1 -2">
      <geom name="occluder" type="box" size="0.02 0.02 0.02" rgba="0.2 0.2 0.2 1" contype="0"
            conaffinity="0"/>
    </body>

    <!-- An outside view of the arm and the target, for videos. -->
    <camera name="outside" pos="2.3 -2.2 1.3" xyaxes="0.7399 0.6727 0 -0.2949 0.3243 0.8988" fovy="40"/>
  </worldbody>

  <!-- The camera looking straight down at the target centre from Z* = 0.8 m, elbow up, wrist_2 away
       from its singularity: the IK starts here. -->
  <keyframe>
    <key name="home" qpos="-0.2945 -1.5959 2.2021 -2.1770 -1.5708 1.2763"/>
  </keyframe>
</mujoco>
