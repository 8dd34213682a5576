<!-- Scene for the three-link walker: floor, light, sky and a side camera that
     follows the centre of mass.  Open with walker-mj view or load through
     walker_mj.sim.mujoco_model.load_model(). -->
<mujoco model="three_link_walker_scene">
  <include file="three_link_walker.xml"/>

  <statistic center="0 0 0.8" extent="2"/>

  <visual>
    <!-- Off-screen framebuffer big enough for 1280x960 renders. -->
    <global offwidth="1280" offheight="960" azimuth="90" elevation="-10"/>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0"
             width="512" height="3072"/>
    <texture name="groundplane" type="2d" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
             rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5"
              reflectance="0.2"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 -2 4" dir="0 0.4 -1" directional="true"/>
    <!-- Flat floor at z = 0; contype=conaffinity=1 so the feet (contype 1) hit it.
         Its friction/solref/solimp are the defaults; the foot geoms set theirs
         (MuJoCo takes the max friction and mixes solref/solimp by solmix). -->
    <geom name="floor" type="plane" size="0 0 0.05" material="groundplane" contype="1"
          conaffinity="1" priority="0"/>
    <!-- Side view from -y: image x = world x, image up = world z; placed in the
         world body, mode trackcom follows the whole model's centre of mass. -->
    <camera name="side" mode="trackcom" pos="0 -4 0.9" xyaxes="1 0 0 0 0 1" fovy="45"/>
  </worldbody>
</mujoco>
