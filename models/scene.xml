<!--
  The teaching scene: Pepper (models/pepper_arms.xml, generated from models/pepper_arms.urdf) standing at
  the origin and facing +x, a floor, lights and two cameras.
  - `front` looks at the robot from +x, from just in front of the demonstrator's area, so a person there
    never hides the robot; it frames the whole robot (640x480 at the default fovy).
  - `overview` looks from the robot's right side at both the robot and the demonstrator.
  - Pepper's own head camera is `CameraTop` (in pepper_arms.xml).
  The area x in [1.2, 2.5] m, |y| < 1 m in front of the robot is kept clear for the demonstrator.
-->
<mujoco model="pepper_scene">
  <include file="pepper_arms.xml"/>

  <statistic center="0.9 0 0.8" extent="2.0"/>

  <visual>
    <global offwidth="1920" offheight="1080" azimuth="160" elevation="-15"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.4 0.4 0.4" specular="0.05 0.05 0.05"/>
    <quality shadowsize="4096"/>
    <map shadowclip="1.5" shadowscale="0.6"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.75 0.82 0.9" rgb2="0.95 0.96 0.97"
             width="256" height="256"/>
    <texture name="floor" type="2d" builtin="checker" rgb1="0.72 0.68 0.62" rgb2="0.64 0.6 0.55"
             width="512" height="512"/>
    <material name="floor" texture="floor" texrepeat="12 12"/>
  </asset>

  <worldbody>
    <light name="key" pos="2.0 -1.5 3.5" dir="-0.45 0.35 -1" directional="true" castshadow="true"
           diffuse="0.55 0.55 0.55"/>
    <light name="fill" pos="-1.0 1.5 2.5" dir="0.3 -0.4 -1" directional="true" castshadow="false"
           diffuse="0.2 0.2 0.2"/>
    <!-- visual only: Pepper is fixed to the world and no arm geom reaches below 0.46 m -->
    <geom name="floor" type="plane" size="8 8 0.05" material="floor" contype="0" conaffinity="0"/>
    <camera name="front" pos="1.15 0 0.75" xyaxes="0 1 0 -0.0866 0 0.9962" fovy="65"/>
    <camera name="overview" pos="1.0 -3.2 1.3" xyaxes="1 0 0 0 0.154 0.988" fovy="50"/>
  </worldbody>
</mujoco>
