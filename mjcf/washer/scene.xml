<mujoco model="washer scene">
  <include file="washer.xml"/>

  <!-- Contact settings for honest sliding (REFERENCES.md, mujoco issue #3328): elliptic
       friction cones with impratio 10 cut the creep of soft contacts under a sustained
       sub-mu push from 0.42 to about 0.02 mm/s; noslip iterations remove the rest.
       Sphere feet keep the over-slide of the Coulomb reference small. -->
  <option timestep="0.0005" integrator="implicitfast" cone="elliptic" impratio="10"
    noslip_iterations="4"/>

  <statistic center="0 0 0.45" extent="1.2"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="150" elevation="-20"/>
  </visual>

  <asset>
    <texture type="2d" name="floor_grid" builtin="checker" mark="edge" rgb1="0.3 0.35 0.4"
      rgb2="0.2 0.25 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="floor_grid" texture="floor_grid" texuniform="true" texrepeat="5 5"
      reflectance="0.1"/>
  </asset>

  <worldbody>
    <light name="scene_light" pos="0 0 3" dir="0 0 -1" directional="true"/>
    <!-- Friction comes from the feet (priority 1); the floor's own value is unused. -->
    <geom name="floor" size="0 0 0.05" type="plane" material="floor_grid" contype="1"
      conaffinity="1"/>
  </worldbody>

  <keyframe>
    <!-- Static equilibrium: tub joints at 0 (spring rest lengths are solved for it),
         cabinet settled on its feet. Recomputed by washsim3d.model for other parameters. -->
    <key name="home" qpos="1.5947e-06 0 -3.2833e-05 1 0 -2.1076e-06 0  0 0 0 1 0 0 0  0"/>
  </keyframe>
</mujoco>
