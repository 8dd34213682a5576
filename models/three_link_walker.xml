<!--
  Planar three-link biped (hip, two rigid legs, torso) of the seed report:
  the MuJoCo counterpart of walker_mj.model.three_link.ThreeLinkModel.

  Conventions (see models/README.md for the full mapping):
  * The robot moves in the world x-z plane (x forward, z up).  The root body is
    the torso, placed at the hip, with slide x, slide z and a hinge about
    (0, -1, 0), so every hinge angle is counter-clockwise when seen from the side
    camera (from -y), as in the seed report.
  * Leg hinges psi_i are measured from the torso: 0 = leg straight down under an
    upright torso.  root hinge theta = q1 + q3 - pi, psi_stance = pi - q3,
    psi_swing = q2 - q3 + pi.
  * The numbers in this file are the WalkerParams defaults (r = 1, l = 0.5, m = 5,
    m_hip = 15, m_torso = 10).  The loader walker_mj.sim.mujoco_model.load_model
    edits masses, lengths and foot positions from any WalkerParams through
    mujoco.MjSpec: this file gives the structure, WalkerParams gives the numbers.
-->
<mujoco model="three_link_walker">
  <!-- autolimits: a joint/actuator is limited iff a range is given (none here). -->
  <compiler angle="radian" autolimits="true" inertiafromgeom="false"/>

  <!-- Physics options, chosen to approach the ideal hybrid model (reasoning and
       measurements in docs/mujoco.md; the comparison issue sweeps them):
       * timestep 0.2 ms: 5 substeps per 1 kHz control period; the foot contact's
         0.5 ms time constant needs timestep <= 0.25 ms (MuJoCo: timeconst >= 2 dt;
         we keep 2.5 dt).  The contact study (reports/default/report.md) times 0.1 ms
         and RK4 against this setting and scores their agreement with the ideal model.
       * implicitfast: the usual stable choice; there is no joint damping, so it
         behaves like semi-implicit Euler here.
       * pyramidal cone, impratio 1: with the elliptic cone the stance foot lost
         contact intermittently under the seed gait's large torques (and MuJoCo
         advises against high impratio with pyramidal cones).
       * noslip_iterations 5: post-processing that suppresses the soft-contact
         creep of the stance foot (ideal: no slip) at little cost (<= 2 contacts). -->
  <option timestep="0.0002" integrator="implicitfast" cone="pyramidal" impratio="1"
          noslip_iterations="5" gravity="0 0 -9.81"/>

  <!-- Control period of the controller-in-the-loop [s] (walker_mj reads it as the
       MujocoSettings.control_dt default; it is rounded to a whole number of timesteps). -->
  <custom>
    <numeric name="control_dt" data="0.001"/>
  </custom>

  <default>
    <default class="walker">
      <!-- Hip motors: ideal torque sources, no limits in the model (the
           controller decides on saturation); gear 1 so ctrl = torque [N m]. -->
      <motor gear="1"/>
      <!-- No passive joint effects: the analytic model has none. -->
      <joint damping="0" armature="0" frictionloss="0"/>
      <default class="visual">
        <!-- Visual-only geoms: never collide, no mass (inertials are explicit). -->
        <geom type="capsule" contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="foot">
        <!-- Collision spheres of the feet.  The contact values below were chosen
             by the contact study of the comparison (docs/validation.md,
             reports/default/report.md): best agreement with the ideal hybrid
             model at the shipped timestep.
             Radius 1 mm (a choice): a sphere rolls, so the hip rides at
             rho + (r - rho) cos(phi) instead of r cos(phi): a curved foot.  The
             gait's slow mid-stance passage makes the period sensitive to it
             (the contact study's foot-radius rows: reports/default/report.md).
             contype=1, conaffinity=0: a foot collides with the floor
             (conaffinity 1) but never with the other foot.
             friction 2: generous Coulomb coefficient (ideal: no slip).  With this
             contact the pyramidal cone (condim 3, noslip on) holds a tangential/
             normal force ratio below the coefficient (scripts/friction_cone.py
             measures the ratio it holds at each friction); the shipped gaits were
             designed for a ratio of at most 0.45.
             condim 3: sliding friction only, the foot rolls freely like the
             analytic pin joint.
             solref (0.5 ms, dampratio 6): a stiff contact whose impact is short
             (its duration: reports/default/report.md; ideal: instantaneous), strongly
             over-damped so the penetration is not sprung back (a critically damped
             contact returns e^-2 = 13.5 % of the approach speed: a bounce; ideal:
             perfectly inelastic).  0.5 ms is 2.5 timesteps, inside MuJoCo's
             stability margin (the study also lists 0.4 ms, which sits at 2 timesteps).
             solimp (0.9, 0.999, 0.2 mm): the impedance rises from MuJoCo's default
             dmin 0.9 at the surface (the lightly penetrating loaded stance foot) to
             0.999 at 0.2 mm, about the depth an impact reaches, so the impact is stiff
             (its duration, depth and dq+ error on the default gait:
             reports/default/report.md).  With a 1 mm width an impact stayed at the
             low impedance: longer, further off the rigid map, and with a period
             residual at every foot radius (docs/arc_feet.md states the figures,
             scripts/arc_feet_residual.py measures them).  dmin 0.99 made the
             stance contact's force drop out for single steps and, at friction <= 1
             or with the elliptic cone, the 0.7-1.0 m/s gaits' stance foot slip and
             lift off near the end of each step (scripts/friction_grid.py).
             priority 1: the foot's friction/solref/solimp are used as they are
             for the foot-floor contact (otherwise MuJoCo mixes them with the
             floor's defaults, which gives a much softer, slower impact). -->
        <geom type="sphere" size="0.001" contype="1" conaffinity="0" condim="3" group="3" priority="1"
              friction="2 0.005 0.0001" solref="0.0005 6" solimp="0.9 0.999 0.0002 0.5 2"
              density="0" rgba="0.9 0.3 0.2 1"/>
      </default>
      <site type="sphere" size="0.01" group="4" rgba="1 1 0 1"/>
    </default>
  </default>

  <asset>
    <material name="torso_mat" rgba="0.25 0.45 0.75 1"/>
    <material name="leg_0_mat" rgba="0.85 0.55 0.2 1"/>
    <material name="leg_1_mat" rgba="0.35 0.7 0.35 1"/>
    <material name="mass_mat" rgba="0.15 0.15 0.15 1"/>
  </asset>

  <worldbody>
    <!-- Root: the torso frame at the hip; pos z = r puts the feet on the floor
         (z = 0) at qpos = 0 (upright torso, both legs straight down). -->
    <body name="torso" pos="0 0 1" childclass="walker">
      <joint name="root_x" type="slide" axis="1 0 0"/>
      <joint name="root_z" type="slide" axis="0 0 1"/>
      <!-- axis (0, -1, 0): positive angle = counter-clockwise seen from -y. -->
      <joint name="root_theta" type="hinge" axis="0 -1 0"/>
      <!-- Hip point mass m_hip.  Rotational inertia 1e-9 kg m^2 (a choice):
           MuJoCo needs a positive inertia; this is 1e-9 of the model's inertia
           scale, well below the 1e-6 agreement the tests ask for. -->
      <inertial pos="0 0 0" mass="15" diaginertia="1e-9 1e-9 1e-9"/>
      <geom name="hip_geom" class="visual" type="sphere" size="0.06" material="mass_mat"/>
      <geom name="torso_geom" class="visual" fromto="0 0 0 0 0 0.5" size="0.02" material="torso_mat"/>
      <site name="hip_site" pos="0 0 0"/>
      <!-- Torso point mass m_torso at distance l above the hip (welded). -->
      <body name="torso_mass" pos="0 0 0.5">
        <inertial pos="0 0 0" mass="10" diaginertia="1e-9 1e-9 1e-9"/>
        <geom name="torso_mass_geom" class="visual" type="sphere" size="0.05" material="torso_mat"/>
        <site name="torso_site" pos="0 0 0"/>
      </body>
      <!-- Legs: hinge at the hip, point mass m at r/2, foot at r. -->
      <body name="leg_0" pos="0 0 0">
        <joint name="hip_0" type="hinge" axis="0 -1 0"/>
        <inertial pos="0 0 -0.5" mass="5" diaginertia="1e-9 1e-9 1e-9"/>
        <geom name="leg_0_geom" class="visual" fromto="0 0 0 0 0 -1" size="0.015" material="leg_0_mat"/>
        <geom name="leg_0_mass_geom" class="visual" type="sphere" size="0.035" pos="0 0 -0.5" material="mass_mat"/>
        <!-- Sphere centre at r - rho: its lowest point is exactly r below the hip
             when the leg is vertical. -->
        <geom name="foot_0" class="foot" pos="0 0 -0.999"/>
        <!-- The analytic foot point (distance r along the leg). -->
        <site name="foot_0_site" pos="0 0 -1"/>
      </body>
      <body name="leg_1" pos="0 0 0">
        <joint name="hip_1" type="hinge" axis="0 -1 0"/>
        <inertial pos="0 0 -0.5" mass="5" diaginertia="1e-9 1e-9 1e-9"/>
        <geom name="leg_1_geom" class="visual" fromto="0 0 0 0 0 -1" size="0.015" material="leg_1_mat"/>
        <geom name="leg_1_mass_geom" class="visual" type="sphere" size="0.035" pos="0 0 -0.5" material="mass_mat"/>
        <geom name="foot_1" class="foot" pos="0 0 -0.999"/>
        <site name="foot_1_site" pos="0 0 -1"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="hip_0_motor" joint="hip_0" class="walker"/>
    <motor name="hip_1_motor" joint="hip_1" class="walker"/>
  </actuator>

  <!-- Touch sensors on the foot sites: normal contact force of each foot [N]
       (sum over contacts inside the site volume; the loader sizes the site to
       contain the foot sphere's contact point). -->
  <sensor>
    <touch name="foot_0_touch" site="foot_0_site"/>
    <touch name="foot_1_touch" site="foot_1_site"/>
  </sensor>

  <!-- home: upright torso, both legs straight down, both feet just touching. -->
  <keyframe>
    <key name="home" qpos="0 0 0 0 0" qvel="0 0 0 0 0" ctrl="0 0"/>
  </keyframe>
</mujoco>
