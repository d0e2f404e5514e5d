<!--
  washsim3d front-loading washing machine (topology; values are the thesis_2002 set).

  Frames: x along the drum axis, pointing out of the door (front); y lateral (left);
  z up. The cabinet frame has its origin on the floor under the cabinet centre.
  Every number here is re-applied from washsim3d.params through mujoco.MjSpec, and a
  test asserts that this file, compiled as it is, equals build_model(thesis_2002()).
  How each number was chosen: mjcf/washer/README.md.
-->
<mujoco model="washer">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="washer">
      <geom contype="0" conaffinity="0"/>
      <site group="3" size="0.008"/>
      <default class="visual">
        <geom group="2" density="0"/>
      </default>
      <default class="foot">
        <!-- priority 1: the foot's friction (the floor's mu) wins over the floor plane's. -->
        <geom type="sphere" size="0.02" contype="1" conaffinity="1" condim="3" priority="1"
          friction="0.4 0.005 0.0001" solref="0.005 1" rgba="0.15 0.15 0.15 1"/>
      </default>
      <default class="spring">
        <tendon width="0.006" rgba="0.8 0.7 0.1 1"/>
      </default>
      <default class="damper">
        <tendon width="0.012" rgba="0.3 0.3 0.35 1" solreffriction="0.002 1"/>
      </default>
      <default class="bellows">
        <tendon width="0.008" rgba="0.1 0.1 0.1 1"/>
      </default>
      <!-- Bumpers: a rubber pad (sphere) on a body welded to the tub, meeting its wall in a
           Kelvin-Voigt contact: solref in MuJoCo's direct format (-stiffness, -damping), set
           per pad from its N/m law and its restitution (washsim3d.machine.bumpers), at a
           near-zero impedance so that the force is that law whatever the configuration. At
           its 5 mm thickness its stop (class bumper_stop) takes over. The geom keeps contype
           = conaffinity = 0: it collides only through its <pair>. -->
      <default class="bumper">
        <geom type="sphere" size="0.015" mass="0.1" rgba="0.1 0.1 0.1 1"/>
        <pair condim="3" friction="0.3 0.3 0.005 0.0001 0.0001" solref="-22000 -40"
          solreffriction="0.02 1" solimp="0.001 0.001 0.001 0.5 2"/>
      </default>
      <default class="bumper_stop">
        <geom type="sphere" size="0.015" mass="0" group="3" rgba="0.1 0.1 0.1 0.3"/>
        <pair condim="3" friction="0.3 0.3 0.005 0.0001 0.0001" solref="0.001 1"
          solimp="0.95 0.95 0.001 0.5 2"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="cabinet" childclass="washer">
      <freejoint name="cabinet_free"/>
      <!-- 77 kg machine (thesis eq. 2.11) minus the 61 kg suspended mass (Table 2.1). -->
      <inertial pos="0 0 0.445" mass="16" diaginertia="2.17794 2.17794 1.66054"/>
      <geom name="cabinet_base" class="visual" type="box" size="0.3 0.3 0.01" pos="0 0 0.05"
        rgba="0.85 0.85 0.88 1"/>
      <geom name="cabinet_top" class="visual" type="box" size="0.3 0.3 0.01" pos="0 0 0.85"
        rgba="0.85 0.85 0.88 0.3"/>
      <geom name="cabinet_left" class="visual" type="box" size="0.3 0.005 0.405" pos="0 0.3 0.445"
        rgba="0.9 0.9 0.92 0.15"/>
      <geom name="cabinet_right" class="visual" type="box" size="0.3 0.005 0.405" pos="0 -0.3 0.445"
        rgba="0.9 0.9 0.92 0.15"/>
      <geom name="cabinet_back" class="visual" type="box" size="0.005 0.3 0.405" pos="-0.3 0 0.445"
        rgba="0.9 0.9 0.92 0.15"/>
      <!-- Front panel with the door: the tub's front bumpers (radius 0.245 m) meet it
           outside the door opening, so a full box stands for it. -->
      <geom name="cabinet_front" class="visual" type="box" size="0.005 0.3 0.405" pos="0.3 0 0.445"
        rgba="0.9 0.9 0.92 0.1"/>
      <geom name="foot_front_left" class="foot" pos="0.26 0.26 0.02"/>
      <geom name="foot_front_right" class="foot" pos="0.26 -0.26 0.02"/>
      <geom name="foot_rear_left" class="foot" pos="-0.26 0.26 0.02"/>
      <geom name="foot_rear_right" class="foot" pos="-0.26 -0.26 0.02"/>
      <site name="cabinet_origin" pos="0 0 0"/>
      <site name="cabinet_imu" pos="0 0 0.85"/>
      <!-- Suspension anchors on the cabinet (top frame, base, front panel). -->
      <site name="spring_front_left_top" pos="0.09 0.15 0.842368"/>
      <site name="spring_front_right_top" pos="0.09 -0.15 0.842368"/>
      <site name="spring_rear_left_top" pos="-0.15 0.15 0.842368"/>
      <site name="spring_rear_right_top" pos="-0.15 -0.15 0.842368"/>
      <site name="damper_left_base" pos="0.115 0.020119 0.039193"/>
      <site name="damper_right_base" pos="-0.125 -0.020119 0.039193"/>
      <site name="bellows_top_panel" pos="0.265 0 0.779904"/>
      <site name="bellows_bottom_panel" pos="0.265 0 0.220096"/>
      <site name="bellows_left_panel" pos="0.265 0.279904 0.5"/>
      <site name="bellows_right_panel" pos="0.265 -0.279904 0.5"/>
      <site name="bellows_upper_left_panel" pos="0.265 0.01421 0.697922"/>
      <site name="bellows_upper_right_panel" pos="0.265 -0.01421 0.697922"/>
      <site name="bellows_lower_right_panel" pos="0.265 -0.01421 0.302078"/>
      <site name="bellows_lower_left_panel" pos="0.265 0.01421 0.302078"/>

      <!-- The tub hangs in the cabinet: slide + ball joints (a free joint must be a child
           of the world), so its coordinates are relative to the cabinet. -->
      <body name="tub" pos="-0.03 0 0.5">
        <joint name="tub_x" type="slide" axis="1 0 0"/>
        <joint name="tub_y" type="slide" axis="0 1 0"/>
        <joint name="tub_z" type="slide" axis="0 0 1"/>
        <joint name="tub_rot" type="ball"/>
        <!-- The shell and counterweights' inertial less the 25 bumper pads' (2.5 kg, their
             centres and inertia; washsim3d.model._take_pads_from_tub): the tub with its
             pads has the mass (42 kg), centre and inertia of the tub without bumpers. -->
        <inertial pos="0.0301266 0 0.036481" mass="39.5"
          fullinertia="2.25788 2.55940 1.61565 0 0.301812 0"/>
        <geom name="tub_shell" type="cylinder" size="0.26" fromto="-0.25 0 0 0.22 0 0"
          shellinertia="true" mass="24" rgba="0.6 0.65 0.7 0.4"/>
        <!-- Concrete counterweights at the front and on top (thesis section 2.1). -->
        <geom name="tub_counterweight_front" type="box" size="0.03 0.14 0.04" pos="0.19 0 -0.17"
          mass="8" rgba="0.5 0.5 0.45 1"/>
        <geom name="tub_counterweight_top" type="box" size="0.12 0.06 0.03" pos="0 0 0.29"
          mass="10" rgba="0.5 0.5 0.45 1"/>
        <!-- Solid stops (progressive bumpers): where each pad is compressed to its thickness a
             geom on the tub body itself (at the outline's corner next to the pad: the rim's,
             the top block's) meets the wall, a contact on the tub's mass (the rubber gone
             solid: the housing does not let the tub through). Massless. -->
        <geom name="bumper_back_0_stop" class="bumper_stop" pos="-0.235 0.26 0"/>
        <geom name="bumper_back_1_stop" class="bumper_stop" pos="-0.235 0.183848 0.183848"/>
        <geom name="bumper_back_2_stop" class="bumper_stop" pos="-0.235 1.59204e-17 0.26"/>
        <geom name="bumper_back_3_stop" class="bumper_stop" pos="-0.235 -0.183848 0.183848"/>
        <geom name="bumper_back_4_stop" class="bumper_stop" pos="-0.235 -0.26 3.18408e-17"/>
        <geom name="bumper_back_5_stop" class="bumper_stop" pos="-0.235 -0.183848 -0.183848"/>
        <geom name="bumper_back_6_stop" class="bumper_stop" pos="-0.235 -4.77612e-17 -0.26"/>
        <geom name="bumper_back_7_stop" class="bumper_stop" pos="-0.235 0.183848 -0.183848"/>
        <geom name="bumper_front_0_stop" class="bumper_stop" pos="0.205 0.26 0"/>
        <geom name="bumper_front_1_stop" class="bumper_stop" pos="0.205 0.183848 0.183848"/>
        <geom name="bumper_front_2_stop" class="bumper_stop" pos="0.205 1.59204e-17 0.26"/>
        <geom name="bumper_front_3_stop" class="bumper_stop" pos="0.205 -0.183848 0.183848"/>
        <geom name="bumper_front_4_stop" class="bumper_stop" pos="0.205 -0.26 3.18408e-17"/>
        <geom name="bumper_front_5_stop" class="bumper_stop" pos="0.205 -0.183848 -0.183848"/>
        <geom name="bumper_front_6_stop" class="bumper_stop" pos="0.205 -4.77612e-17 -0.26"/>
        <geom name="bumper_front_7_stop" class="bumper_stop" pos="0.205 0.183848 -0.183848"/>
        <geom name="bumper_left_rear_stop" class="bumper_stop" pos="-0.25 0.245 0"/>
        <geom name="bumper_left_front_stop" class="bumper_stop" pos="0.22 0.245 0"/>
        <geom name="bumper_right_rear_stop" class="bumper_stop" pos="-0.25 -0.245 0"/>
        <geom name="bumper_right_front_stop" class="bumper_stop" pos="0.22 -0.245 0"/>
        <geom name="bumper_top_0_stop" class="bumper_stop" pos="0.12 0.06 0.305"/>
        <geom name="bumper_top_1_stop" class="bumper_stop" pos="0.12 -0.06 0.305"/>
        <geom name="bumper_top_2_stop" class="bumper_stop" pos="-0.12 0.06 0.305"/>
        <geom name="bumper_top_3_stop" class="bumper_stop" pos="-0.12 -0.06 0.305"/>
        <geom name="bumper_base_stop" class="bumper_stop" pos="0 0 -0.245"/>
        <site name="tub_imu" pos="0.22 0 0"/>
        <site name="spring_front_left_tub" pos="0.12 0.15 0.212368"/>
        <site name="spring_front_right_tub" pos="0.12 -0.15 0.212368"/>
        <site name="spring_rear_left_tub" pos="-0.12 0.15 0.212368"/>
        <site name="spring_rear_right_tub" pos="-0.12 -0.15 0.212368"/>
        <site name="damper_left_tub" pos="0.145 0.13 -0.225167"/>
        <site name="damper_right_tub" pos="-0.095 -0.13 -0.225167"/>
        <site name="bellows_top_tub" pos="0.22 0 0.15"/>
        <site name="bellows_bottom_tub" pos="0.22 0 -0.15"/>
        <site name="bellows_left_tub" pos="0.22 0.15 0"/>
        <site name="bellows_right_tub" pos="0.22 -0.15 0"/>
        <site name="bellows_upper_left_tub" pos="0.22 0.106066 0.106066"/>
        <site name="bellows_upper_right_tub" pos="0.22 -0.106066 0.106066"/>
        <site name="bellows_lower_right_tub" pos="0.22 -0.106066 -0.106066"/>
        <site name="bellows_lower_left_tub" pos="0.22 0.106066 -0.106066"/>

        <body name="drum" pos="0 0 0">
          <!-- Bearing and air damping B and the axial inertia J_dsm fit the thesis's
               coast-down time constants (section 3.3.2); see washsim3d.drive. -->
          <joint name="drum_spin" type="hinge" axis="1 0 0" damping="0.07032"/>
          <inertial pos="0 0 0" mass="11" diaginertia="0.22594 0.45 0.45"/>
          <geom name="drum_shell" class="visual" type="cylinder" size="0.24"
            fromto="-0.19 0 0 0.19 0 0" rgba="0.75 0.75 0.78 0.5"/>
          <!-- Stripe so that the drum's rotation is visible. -->
          <geom name="drum_marker" class="visual" type="box" size="0.18 0.01 0.005" pos="0 0 0.235"
            rgba="0.9 0.2 0.2 1"/>
          <!-- Balanced laundry: a shell pressed to the drum wall. -->
          <body name="laundry" pos="0 0 0">
            <geom name="laundry_shell" type="cylinder" size="0.22" fromto="-0.171 0 0 0.171 0 0"
              shellinertia="true" mass="4.5" rgba="0.3 0.5 0.8 0.3"/>
          </body>
          <site name="drum_axis" pos="0 0 0"/>
          <!-- m_u = 0.7 kg m = 3.5 kg at r = 0.2 m (thesis Table 2.1). -->
          <body name="unbalance" pos="0 0 -0.2">
            <inertial pos="0 0 0" mass="3.5" diaginertia="1e-6 1e-6 1e-6"/>
            <geom name="unbalance_mass" class="visual" type="sphere" size="0.035"
              rgba="0.9 0.3 0.1 1"/>
          </body>
        </body>
        <!-- Bumpers (washsim3d.geometry.bumper_layout): each pad stands 5 mm proud of the
             tub's outline on its wall's side, on a body welded to the tub (no joint). -->
        <body name="bumper_back_0" pos="-0.24 0.245 0">
          <geom name="bumper_back_0_pad" class="bumper"/>
        </body>
        <body name="bumper_back_1" pos="-0.24 0.173241 0.173241">
          <geom name="bumper_back_1_pad" class="bumper"/>
        </body>
        <body name="bumper_back_2" pos="-0.24 0 0.245">
          <geom name="bumper_back_2_pad" class="bumper"/>
        </body>
        <body name="bumper_back_3" pos="-0.24 -0.173241 0.173241">
          <geom name="bumper_back_3_pad" class="bumper"/>
        </body>
        <body name="bumper_back_4" pos="-0.24 -0.245 0">
          <geom name="bumper_back_4_pad" class="bumper"/>
        </body>
        <body name="bumper_back_5" pos="-0.24 -0.173241 -0.173241">
          <geom name="bumper_back_5_pad" class="bumper"/>
        </body>
        <body name="bumper_back_6" pos="-0.24 0 -0.245">
          <geom name="bumper_back_6_pad" class="bumper"/>
        </body>
        <body name="bumper_back_7" pos="-0.24 0.173241 -0.173241">
          <geom name="bumper_back_7_pad" class="bumper"/>
        </body>
        <body name="bumper_front_0" pos="0.21 0.245 0">
          <geom name="bumper_front_0_pad" class="bumper"/>
        </body>
        <body name="bumper_front_1" pos="0.21 0.173241 0.173241">
          <geom name="bumper_front_1_pad" class="bumper"/>
        </body>
        <body name="bumper_front_2" pos="0.21 0 0.245">
          <geom name="bumper_front_2_pad" class="bumper"/>
        </body>
        <body name="bumper_front_3" pos="0.21 -0.173241 0.173241">
          <geom name="bumper_front_3_pad" class="bumper"/>
        </body>
        <body name="bumper_front_4" pos="0.21 -0.245 0">
          <geom name="bumper_front_4_pad" class="bumper"/>
        </body>
        <body name="bumper_front_5" pos="0.21 -0.173241 -0.173241">
          <geom name="bumper_front_5_pad" class="bumper"/>
        </body>
        <body name="bumper_front_6" pos="0.21 0 -0.245">
          <geom name="bumper_front_6_pad" class="bumper"/>
        </body>
        <body name="bumper_front_7" pos="0.21 0.173241 -0.173241">
          <geom name="bumper_front_7_pad" class="bumper"/>
        </body>
        <body name="bumper_left_rear" pos="-0.2425 0.25 0">
          <geom name="bumper_left_rear_pad" class="bumper"/>
        </body>
        <body name="bumper_left_front" pos="0.2125 0.25 0">
          <geom name="bumper_left_front_pad" class="bumper"/>
        </body>
        <body name="bumper_right_rear" pos="-0.2425 -0.25 0">
          <geom name="bumper_right_rear_pad" class="bumper"/>
        </body>
        <body name="bumper_right_front" pos="0.2125 -0.25 0">
          <geom name="bumper_right_front_pad" class="bumper"/>
        </body>
        <body name="bumper_top_0" pos="0.105 0.045 0.31">
          <geom name="bumper_top_0_pad" class="bumper"/>
        </body>
        <body name="bumper_top_1" pos="0.105 -0.045 0.31">
          <geom name="bumper_top_1_pad" class="bumper"/>
        </body>
        <body name="bumper_top_2" pos="-0.105 0.045 0.31">
          <geom name="bumper_top_2_pad" class="bumper"/>
        </body>
        <body name="bumper_top_3" pos="-0.105 -0.045 0.31">
          <geom name="bumper_top_3_pad" class="bumper"/>
        </body>
        <body name="bumper_base" pos="0 0 -0.25">
          <geom name="bumper_base_pad" class="bumper"/>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <!-- Four top springs (Tuerkay et al. 1995 use four, 3099 N/m each):
         4 k_s + 2 k_b cos^2(30 deg) = k_eq = 16000 N/m (thesis Table 2.1). Rest lengths are
         solved so that home (tub joints at 0) is static equilibrium. -->
    <spatial name="spring_front_left" class="spring" stiffness="3625" springlength="0.08219">
      <site site="spring_front_left_top"/>
      <site site="spring_front_left_tub"/>
    </spatial>
    <spatial name="spring_front_right" class="spring" stiffness="3625" springlength="0.08219">
      <site site="spring_front_right_top"/>
      <site site="spring_front_right_tub"/>
    </spatial>
    <spatial name="spring_rear_left" class="spring" stiffness="3625" springlength="0.09527">
      <site site="spring_rear_left_top"/>
      <site site="spring_rear_left_tub"/>
    </spatial>
    <spatial name="spring_rear_right" class="spring" stiffness="3625" springlength="0.09527">
      <site site="spring_rear_right_top"/>
      <site site="spring_rear_right_tub"/>
    </spatial>
    <!-- Two bottom dampers in a V, 25 deg from vertical, placed diagonally: the left one
         0.12 m ahead of the suspended centre of mass, the right one 0.12 m behind it (so
         pitch and yaw are damped). With the gasket's share,
         2 c cos^2(25 deg) + 8 c_b cos^2(30 deg) / 2 = c_eq = 515 N s/m (thesis Table 2.1). -->
    <spatial name="damper_left" class="damper" damping="276.97">
      <site site="damper_left_base"/>
      <site site="damper_left_tub"/>
    </spatial>
    <spatial name="damper_right" class="damper" damping="276.97">
      <site site="damper_right_base"/>
      <site site="damper_right_tub"/>
    </spatial>
    <!-- Bellows (door gasket): eight elements around the door ring, leaning 30 deg forward:
         four radial (top, bottom, left, right) and four tangential at 45 deg (alternately
         anticlockwise and clockwise: torsion about the drum axis), each
         F = k d + k3 d^3 (progressive; k3 = k / (0.12 m)^2), viscous damping, and in
         thesis_2002_friction a Coulomb level (frictionloss: rubber hysteresis). -->
    <spatial name="bellows_top" class="bellows" stiffness="500 0 34722.2" damping="20" springlength="0.15">
      <site site="bellows_top_tub"/>
      <site site="bellows_top_panel"/>
    </spatial>
    <spatial name="bellows_bottom" class="bellows" stiffness="500 0 34722.2" damping="20" springlength="0.15">
      <site site="bellows_bottom_tub"/>
      <site site="bellows_bottom_panel"/>
    </spatial>
    <spatial name="bellows_left" class="bellows" stiffness="500 0 34722.2" damping="20" springlength="0.15">
      <site site="bellows_left_tub"/>
      <site site="bellows_left_panel"/>
    </spatial>
    <spatial name="bellows_right" class="bellows" stiffness="500 0 34722.2" damping="20" springlength="0.15">
      <site site="bellows_right_tub"/>
      <site site="bellows_right_panel"/>
    </spatial>
    <spatial name="bellows_upper_left" class="bellows" stiffness="500 0 34722.2" damping="20" springlength="0.15">
      <site site="bellows_upper_left_tub"/>
      <site site="bellows_upper_left_panel"/>
    </spatial>
    <spatial name="bellows_upper_right" class="bellows" stiffness="500 0 34722.2" damping="20" springlength="0.15">
      <site site="bellows_upper_right_tub"/>
      <site site="bellows_upper_right_panel"/>
    </spatial>
    <spatial name="bellows_lower_right" class="bellows" stiffness="500 0 34722.2" damping="20" springlength="0.15">
      <site site="bellows_lower_right_tub"/>
      <site site="bellows_lower_right_panel"/>
    </spatial>
    <spatial name="bellows_lower_left" class="bellows" stiffness="500 0 34722.2" damping="20" springlength="0.15">
      <site site="bellows_lower_left_tub"/>
      <site site="bellows_lower_left_panel"/>
    </spatial>
  </tendon>

  <!-- Each bumper meets its wall through an explicit pair: the tub is a child of the
       cabinet, so MuJoCo's parent filter (and contype 0) would drop the collision. -->
  <contact>
    <pair name="bumper_back_0_pair" class="bumper" geom1="bumper_back_0_pad" geom2="cabinet_back"/>
    <pair name="bumper_back_1_pair" class="bumper" geom1="bumper_back_1_pad" geom2="cabinet_back"/>
    <pair name="bumper_back_2_pair" class="bumper" geom1="bumper_back_2_pad" geom2="cabinet_back"/>
    <pair name="bumper_back_3_pair" class="bumper" geom1="bumper_back_3_pad" geom2="cabinet_back"/>
    <pair name="bumper_back_4_pair" class="bumper" geom1="bumper_back_4_pad" geom2="cabinet_back"/>
    <pair name="bumper_back_5_pair" class="bumper" geom1="bumper_back_5_pad" geom2="cabinet_back"/>
    <pair name="bumper_back_6_pair" class="bumper" geom1="bumper_back_6_pad" geom2="cabinet_back"/>
    <pair name="bumper_back_7_pair" class="bumper" geom1="bumper_back_7_pad" geom2="cabinet_back"/>
    <pair name="bumper_front_0_pair" class="bumper" geom1="bumper_front_0_pad" geom2="cabinet_front"/>
    <pair name="bumper_front_1_pair" class="bumper" geom1="bumper_front_1_pad" geom2="cabinet_front"/>
    <pair name="bumper_front_2_pair" class="bumper" geom1="bumper_front_2_pad" geom2="cabinet_front"/>
    <pair name="bumper_front_3_pair" class="bumper" geom1="bumper_front_3_pad" geom2="cabinet_front"/>
    <pair name="bumper_front_4_pair" class="bumper" geom1="bumper_front_4_pad" geom2="cabinet_front"/>
    <pair name="bumper_front_5_pair" class="bumper" geom1="bumper_front_5_pad" geom2="cabinet_front"/>
    <pair name="bumper_front_6_pair" class="bumper" geom1="bumper_front_6_pad" geom2="cabinet_front"/>
    <pair name="bumper_front_7_pair" class="bumper" geom1="bumper_front_7_pad" geom2="cabinet_front"/>
    <pair name="bumper_left_rear_pair" class="bumper" geom1="bumper_left_rear_pad" geom2="cabinet_left"/>
    <pair name="bumper_left_front_pair" class="bumper" geom1="bumper_left_front_pad" geom2="cabinet_left"/>
    <pair name="bumper_right_rear_pair" class="bumper" geom1="bumper_right_rear_pad" geom2="cabinet_right"/>
    <pair name="bumper_right_front_pair" class="bumper" geom1="bumper_right_front_pad" geom2="cabinet_right"/>
    <pair name="bumper_top_0_pair" class="bumper" geom1="bumper_top_0_pad" geom2="cabinet_top"/>
    <pair name="bumper_top_1_pair" class="bumper" geom1="bumper_top_1_pad" geom2="cabinet_top"/>
    <pair name="bumper_top_2_pair" class="bumper" geom1="bumper_top_2_pad" geom2="cabinet_top"/>
    <pair name="bumper_top_3_pair" class="bumper" geom1="bumper_top_3_pad" geom2="cabinet_top"/>
    <pair name="bumper_base_pair" class="bumper" geom1="bumper_base_pad" geom2="cabinet_base"/>
    <pair name="bumper_back_0_stop_pair" class="bumper_stop" geom1="bumper_back_0_stop" geom2="cabinet_back"/>
    <pair name="bumper_back_1_stop_pair" class="bumper_stop" geom1="bumper_back_1_stop" geom2="cabinet_back"/>
    <pair name="bumper_back_2_stop_pair" class="bumper_stop" geom1="bumper_back_2_stop" geom2="cabinet_back"/>
    <pair name="bumper_back_3_stop_pair" class="bumper_stop" geom1="bumper_back_3_stop" geom2="cabinet_back"/>
    <pair name="bumper_back_4_stop_pair" class="bumper_stop" geom1="bumper_back_4_stop" geom2="cabinet_back"/>
    <pair name="bumper_back_5_stop_pair" class="bumper_stop" geom1="bumper_back_5_stop" geom2="cabinet_back"/>
    <pair name="bumper_back_6_stop_pair" class="bumper_stop" geom1="bumper_back_6_stop" geom2="cabinet_back"/>
    <pair name="bumper_back_7_stop_pair" class="bumper_stop" geom1="bumper_back_7_stop" geom2="cabinet_back"/>
    <pair name="bumper_front_0_stop_pair" class="bumper_stop" geom1="bumper_front_0_stop" geom2="cabinet_front"/>
    <pair name="bumper_front_1_stop_pair" class="bumper_stop" geom1="bumper_front_1_stop" geom2="cabinet_front"/>
    <pair name="bumper_front_2_stop_pair" class="bumper_stop" geom1="bumper_front_2_stop" geom2="cabinet_front"/>
    <pair name="bumper_front_3_stop_pair" class="bumper_stop" geom1="bumper_front_3_stop" geom2="cabinet_front"/>
    <pair name="bumper_front_4_stop_pair" class="bumper_stop" geom1="bumper_front_4_stop" geom2="cabinet_front"/>
    <pair name="bumper_front_5_stop_pair" class="bumper_stop" geom1="bumper_front_5_stop" geom2="cabinet_front"/>
    <pair name="bumper_front_6_stop_pair" class="bumper_stop" geom1="bumper_front_6_stop" geom2="cabinet_front"/>
    <pair name="bumper_front_7_stop_pair" class="bumper_stop" geom1="bumper_front_7_stop" geom2="cabinet_front"/>
    <pair name="bumper_left_rear_stop_pair" class="bumper_stop" geom1="bumper_left_rear_stop" geom2="cabinet_left"/>
    <pair name="bumper_left_front_stop_pair" class="bumper_stop" geom1="bumper_left_front_stop" geom2="cabinet_left"/>
    <pair name="bumper_right_rear_stop_pair" class="bumper_stop" geom1="bumper_right_rear_stop" geom2="cabinet_right"/>
    <pair name="bumper_right_front_stop_pair" class="bumper_stop" geom1="bumper_right_front_stop" geom2="cabinet_right"/>
    <pair name="bumper_top_0_stop_pair" class="bumper_stop" geom1="bumper_top_0_stop" geom2="cabinet_top"/>
    <pair name="bumper_top_1_stop_pair" class="bumper_stop" geom1="bumper_top_1_stop" geom2="cabinet_top"/>
    <pair name="bumper_top_2_stop_pair" class="bumper_stop" geom1="bumper_top_2_stop" geom2="cabinet_top"/>
    <pair name="bumper_top_3_stop_pair" class="bumper_stop" geom1="bumper_top_3_stop" geom2="cabinet_top"/>
    <pair name="bumper_base_stop_pair" class="bumper_stop" geom1="bumper_base_stop" geom2="cabinet_base"/>
  </contact>

  <actuator>
    <!-- Direct-drive motor torque (thesis section 3.3), set by the drive model. -->
    <motor name="drum_motor" joint="drum_spin" gear="1"/>
    <!-- Speed hold for constant-speed studies; kv = 0 disables it. -->
    <velocity name="drum_servo" joint="drum_spin" kv="10000"/>
    <!-- Forces of damper laws MuJoCo lacks (MR, friction), written by callbacks. -->
    <motor name="damper_left_force" tendon="damper_left" gear="1"/>
    <motor name="damper_right_force" tendon="damper_right" gear="1"/>
  </actuator>

  <sensor>
    <accelerometer name="tub_accel" site="tub_imu"/>
    <accelerometer name="cabinet_accel" site="cabinet_imu"/>
    <jointpos name="drum_angle" joint="drum_spin"/>
    <jointvel name="drum_speed" joint="drum_spin"/>
    <tendonpos name="damper_left_stroke" tendon="damper_left"/>
    <tendonpos name="damper_right_stroke" tendon="damper_right"/>
    <tendonvel name="damper_left_velocity" tendon="damper_left"/>
    <tendonvel name="damper_right_velocity" tendon="damper_right"/>
    <contact name="foot_front_left_force" geom1="foot_front_left" data="found force"
      reduce="netforce"/>
    <contact name="foot_front_right_force" geom1="foot_front_right" data="found force"
      reduce="netforce"/>
    <contact name="foot_rear_left_force" geom1="foot_rear_left" data="found force"
      reduce="netforce"/>
    <contact name="foot_rear_right_force" geom1="foot_rear_right" data="found force"
      reduce="netforce"/>
    <!-- Each pad's contact force and depth on its wall (the pad's law; its compression). -->
    <contact name="bumper_back_0_pad_force" geom1="bumper_back_0_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_back_1_pad_force" geom1="bumper_back_1_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_back_2_pad_force" geom1="bumper_back_2_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_back_3_pad_force" geom1="bumper_back_3_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_back_4_pad_force" geom1="bumper_back_4_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_back_5_pad_force" geom1="bumper_back_5_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_back_6_pad_force" geom1="bumper_back_6_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_back_7_pad_force" geom1="bumper_back_7_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_front_0_pad_force" geom1="bumper_front_0_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_front_1_pad_force" geom1="bumper_front_1_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_front_2_pad_force" geom1="bumper_front_2_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_front_3_pad_force" geom1="bumper_front_3_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_front_4_pad_force" geom1="bumper_front_4_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_front_5_pad_force" geom1="bumper_front_5_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_front_6_pad_force" geom1="bumper_front_6_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_front_7_pad_force" geom1="bumper_front_7_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_left_rear_pad_force" geom1="bumper_left_rear_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_left_front_pad_force" geom1="bumper_left_front_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_right_rear_pad_force" geom1="bumper_right_rear_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_right_front_pad_force" geom1="bumper_right_front_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_top_0_pad_force" geom1="bumper_top_0_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_top_1_pad_force" geom1="bumper_top_1_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_top_2_pad_force" geom1="bumper_top_2_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_top_3_pad_force" geom1="bumper_top_3_pad" data="force dist" reduce="mindist"/>
    <contact name="bumper_base_pad_force" geom1="bumper_base_pad" data="force dist" reduce="mindist"/>
    <!-- The stops' forces on their walls (the strikes' share beyond the pads' law). -->
    <contact name="bumper_back_0_stop_force" geom1="bumper_back_0_stop" data="force" reduce="netforce"/>
    <contact name="bumper_back_1_stop_force" geom1="bumper_back_1_stop" data="force" reduce="netforce"/>
    <contact name="bumper_back_2_stop_force" geom1="bumper_back_2_stop" data="force" reduce="netforce"/>
    <contact name="bumper_back_3_stop_force" geom1="bumper_back_3_stop" data="force" reduce="netforce"/>
    <contact name="bumper_back_4_stop_force" geom1="bumper_back_4_stop" data="force" reduce="netforce"/>
    <contact name="bumper_back_5_stop_force" geom1="bumper_back_5_stop" data="force" reduce="netforce"/>
    <contact name="bumper_back_6_stop_force" geom1="bumper_back_6_stop" data="force" reduce="netforce"/>
    <contact name="bumper_back_7_stop_force" geom1="bumper_back_7_stop" data="force" reduce="netforce"/>
    <contact name="bumper_front_0_stop_force" geom1="bumper_front_0_stop" data="force" reduce="netforce"/>
    <contact name="bumper_front_1_stop_force" geom1="bumper_front_1_stop" data="force" reduce="netforce"/>
    <contact name="bumper_front_2_stop_force" geom1="bumper_front_2_stop" data="force" reduce="netforce"/>
    <contact name="bumper_front_3_stop_force" geom1="bumper_front_3_stop" data="force" reduce="netforce"/>
    <contact name="bumper_front_4_stop_force" geom1="bumper_front_4_stop" data="force" reduce="netforce"/>
    <contact name="bumper_front_5_stop_force" geom1="bumper_front_5_stop" data="force" reduce="netforce"/>
    <contact name="bumper_front_6_stop_force" geom1="bumper_front_6_stop" data="force" reduce="netforce"/>
    <contact name="bumper_front_7_stop_force" geom1="bumper_front_7_stop" data="force" reduce="netforce"/>
    <contact name="bumper_left_rear_stop_force" geom1="bumper_left_rear_stop" data="force" reduce="netforce"/>
    <contact name="bumper_left_front_stop_force" geom1="bumper_left_front_stop" data="force" reduce="netforce"/>
    <contact name="bumper_right_rear_stop_force" geom1="bumper_right_rear_stop" data="force" reduce="netforce"/>
    <contact name="bumper_right_front_stop_force" geom1="bumper_right_front_stop" data="force" reduce="netforce"/>
    <contact name="bumper_top_0_stop_force" geom1="bumper_top_0_stop" data="force" reduce="netforce"/>
    <contact name="bumper_top_1_stop_force" geom1="bumper_top_1_stop" data="force" reduce="netforce"/>
    <contact name="bumper_top_2_stop_force" geom1="bumper_top_2_stop" data="force" reduce="netforce"/>
    <contact name="bumper_top_3_stop_force" geom1="bumper_top_3_stop" data="force" reduce="netforce"/>
    <contact name="bumper_base_stop_force" geom1="bumper_base_stop" data="force" reduce="netforce"/>
  </sensor>
</mujoco>
