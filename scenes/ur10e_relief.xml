<!-- pvsim's relief scene: the scene of ur10e_target.xml (arm, table, poster target, lights) with textured
     boxes and a cylinder of different heights standing on the poster, inside the desired view, so that
     the depth of the target varies across the image (docs/camera.md#the-relief-scene). The objects
     sit in a body with the target's frame (x along the texture's width, y down its rows, z into the
     table): a geom's top is at z = -(its height). They never collide. -->
<mujoco model="pvsim_ur10e_relief">
  <include file="ur10e_target.xml"/>

  <asset>
    <texture name="relief_brick" type="2d" file="../textures/brick.png"/>
    <texture name="relief_gravel" type="2d" file="../textures/gravel.png"/>
    <texture name="relief_coins" type="2d" file="../textures/coins.png"/>
    <texture name="relief_camera" type="2d" file="../textures/camera.png"/>
    <!-- texuniform: the texture repeats per metre of surface (10 times), the same on every face. -->
    <material name="relief_brick" texture="relief_brick" texuniform="true" texrepeat="10 10" specular="0"
              shininess="0" reflectance="0"/>
    <material name="relief_gravel" texture="relief_gravel" texuniform="true" texrepeat="10 10" specular="0"
              shininess="0" reflectance="0"/>
    <material name="relief_coins" texture="relief_coins" texuniform="true" texrepeat="10 10" specular="0"
              shininess="0" reflectance="0"/>
    <material name="relief_camera" texture="relief_camera" texuniform="true" texrepeat="10 10" specular="0"
              shininess="0" reflectance="0"/>
  </asset>

  <worldbody>
    <body name="relief" pos="0.6 0 -0.499" xyaxes="-1 0 0 0 1 0">
      <!-- heights 6, 3, 9 and 1.5 cm: tops at depths 0.74, 0.77, 0.71 and 0.785 m in the desired camera
           (Z* = 0.8 m) -->
      <geom name="relief_box_high" type="box" pos="-0.07 -0.05 -0.03" size="0.035 0.03 0.03"
            material="relief_brick" contype="0" conaffinity="0"/>
      <geom name="relief_box_low" type="box" pos="0.06 0.045 -0.015" size="0.04 0.025 0.015"
            material="relief_gravel" contype="0" conaffinity="0"/>
      <geom name="relief_cylinder" type="cylinder" pos="0.07 -0.055 -0.045" size="0.025 0.045"
            material="relief_coins" contype="0" conaffinity="0"/>
      <geom name="relief_slab" type="box" pos="-0.05 0.06 -0.0075" size="0.05 0.02 0.0075"
            material="relief_camera" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
</mujoco>
