<!-- Barrett hand (BH8-280), floating on six actuated wrist joints.

  Kinematics: GraspIt!'s Barrett model (models/robots/Barrett/Barrett.xml) converted to metres.
  Masses: Barrett wiki. Every number is explained in README.md's numbered log; "(log N)" points there.

  Palm frame (= the palm body's frame, = GraspIt!'s Barrett base frame):
    origin at the centre of the palm face, +z the approach direction (palm normal, out toward the
    object), +x from F2 toward F1, +y from F3 toward F1/F2. F1/F2 knuckles at (+-0.025, 0),
    F3 at (0, -0.05).

  Commands (ctrl, in this order):
    wrist_x wrist_y wrist_z   slide targets (m) along the wrist mount's axes
    wrist_rx wrist_ry wrist_rz  intrinsic X-Y'-Z'' angle targets (rad) about the mount
    spread                    spread angle target (rad), 0..pi
    f1 f2 f3                  finger closure target (rad), 0 open .. 2.46 closed
  The wrist servos are PD with damping on absolute velocity; a trajectory is tracked without lag
  when its ctrl leads by kv/kp times its velocity (graspsim.assets.hand.wrist_ctrl does this).
-->
<mujoco model="barrett">
  <compiler angle="radian" autolimits="true"/>

  <!-- log 9: 2 ms step, Euler (explicit actuator damping: no drive lag in held objects), elliptic cones. -->
  <option timestep="0.002" integrator="Euler" cone="elliptic" impratio="100"/>

  <!-- One user number per site: a virtual contact's friction coefficient (log 11). -->
  <size nuser_site="1"/>

  <default>
    <default class="barrett">
      <geom type="box"/>
      <!-- Tendons are bookkeeping (closure, coupling, spread): hidden from the default view. -->
      <tendon group="4"/>
      <default class="visual">
        <geom group="2" contype="0" conaffinity="0" density="0" rgba="0.15 0.15 0.15 1"/>
        <default class="visual_palm">
          <geom rgba="0.7 0.7 0.72 1"/>
        </default>
      </default>
      <!-- log 10: hand geoms collide with the world and objects (contype 1) but not with each other. -->
      <default class="collision">
        <geom group="3" contype="2" conaffinity="1" density="0" condim="4"
              friction="1 0.005 0.0001" solref="0.004 1" solimp="0.95 0.99 0.001" rgba="0.9 0.4 0.2 0.5"/>
        <default class="palm_collision">
          <geom condim="3" friction="0.4 0.005 0.0001"/>
        </default>
      </default>
      <default class="virtual_contact">
        <site group="4" type="sphere" size="0.002" rgba="0.1 0.8 0.2 1"/>
      </default>
      <default class="fingertip">
        <site group="4" type="sphere" size="0.003" rgba="0.9 0.1 0.1 1"/>
      </default>

      <!-- log 5, 6: wrist servos, kp and kv per axis; no ctrlrange (targets are world offsets);
           the hinges carry the arm wrist drive's reflected inertia (armature, log 6). -->
      <default class="wrist_slide">
        <joint type="slide" damping="0" armature="0"/>
        <position kp="20000" kv="350" forcerange="-400 400"/>
      </default>
      <default class="wrist_hinge">
        <joint type="hinge" damping="0" armature="0.01"/>
        <position kp="300" kv="3" forcerange="-60 60"/>
      </default>
      <!-- log 7: spread, both knuckles coupled 1:1 by an equality, driven by one stiff servo. -->
      <default class="spread">
        <joint range="0 3.1415927" damping="0.5" armature="0.001"/>
      </default>
      <!-- log 8: finger joints. Damping sets the closing speed; distal damping is larger than
           3x the proximal's so that, closing freely, the coupling limit carries the distal. -->
      <default class="proximal">
        <joint range="0 2.44" damping="0.64" armature="0.0005" solreflimit="0.004 1" solimplimit="0.95 0.99 0.001"/>
      </default>
      <default class="distal">
        <joint range="0 0.84" damping="0.96" armature="0.0005" solreflimit="0.004 1" solimplimit="0.95 0.99 0.001"/>
      </default>
      <default class="finger">
        <position kp="60" ctrlrange="0 2.5" forcerange="-1.95 1.95"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- The palm body is the hand's root; its pose at zero wrist joints is the wrist mount. -->
    <body name="palm" childclass="barrett" gravcomp="1">
      <inertial pos="0.00000336 -0.003736 -0.04783" mass="0.609" diaginertia="0.000572 0.000572 0.000603"/>
      <joint name="wrist_x" class="wrist_slide" axis="1 0 0"/>
      <joint name="wrist_y" class="wrist_slide" axis="0 1 0"/>
      <joint name="wrist_z" class="wrist_slide" axis="0 0 1"/>
      <joint name="wrist_rx" class="wrist_hinge" axis="1 0 0"/>
      <joint name="wrist_ry" class="wrist_hinge" axis="0 1 0"/>
      <joint name="wrist_rz" class="wrist_hinge" axis="0 0 1"/>
      <site name="palm" group="4" type="box" size="0.004 0.004 0.0005" rgba="0.2 0.2 0.9 1"/>

      <!-- log 3: palm face plate (top at z=0), housing, F3's fixed knuckle. -->
      <geom name="palm_plate_visual" class="visual_palm" pos="0 0 -0.0049" size="0.038 0.0265 0.0049"/>
      <geom name="palm_body_visual" class="visual_palm" type="cylinder" pos="0 0 -0.04635" size="0.0445 0.03655"/>
      <geom name="f3_knuckle_visual" class="visual_palm" pos="0 -0.0472 -0.011" size="0.0124 0.0172 0.0235"/>
      <geom name="palm_plate" class="palm_collision" pos="0 0 -0.0049" size="0.038 0.0265 0.0049"/>
      <geom name="palm_body" class="palm_collision" type="cylinder" pos="0 0 -0.04635" size="0.0445 0.03655"/>
      <geom name="f3_knuckle" class="palm_collision" pos="0 -0.0472 -0.011" size="0.0124 0.0172 0.0235"/>

      <!-- log 11: GraspIt!'s four palm virtual contacts, normal = palm normal, mu 0.2. -->
      <site name="vc_palm_0" class="virtual_contact" pos="0.020000 -0.010364 0" zaxis="0 0 1" user="0.2"/>
      <site name="vc_palm_1" class="virtual_contact" pos="0.020000 0.009636 0" zaxis="0 0 1" user="0.2"/>
      <site name="vc_palm_2" class="virtual_contact" pos="-0.020000 -0.010364 0" zaxis="0 0 1" user="0.2"/>
      <site name="vc_palm_3" class="virtual_contact" pos="-0.020000 0.009636 0" zaxis="0 0 1" user="0.2"/>

      <!-- F1: GraspIt! chain 0, base (25, 0, -1) mm rotated 180 deg about y; spread axis = -z. -->
      <body name="f1_knuckle" pos="0.025 0 -0.001" euler="0 3.1415927 1.5707963" gravcomp="1">
        <inertial pos="0.03242 0 0.0151" mass="0.141" diaginertia="0.0000321 0.0000388 0.0000211"/>
        <joint name="f1_spread" class="spread" axis="0 0 1"/>
        <geom name="f1_knuckle_visual" class="visual" pos="0.0472 0 0.0105" size="0.0172 0.0124 0.023"/>
        <geom name="f1_knuckle" class="collision" pos="0.0472 0 0.0105" size="0.0172 0.0124 0.023"/>
        <body name="f1_proximal" pos="0.05 0 0" euler="-1.5707963 0 0.0872665" gravcomp="1">
          <inertial pos="0.03737 -0.000818 0.00016" mass="0.062" diaginertia="0.00000536 0.0000192 0.0000209"/>
          <joint name="f1_prox" class="proximal" axis="0 0 1"/>
          <geom name="f1_proximal_visual" class="visual" pos="0.035081 0.000954 0" euler="0 0 -0.0459447" size="0.029 0.013064 0.0094"/>
          <geom name="f1_proximal" class="collision" pos="0.035081 0.000954 0" euler="0 0 -0.0459447" size="0.029 0.013064 0.0094"/>
          <site name="vc_f1_prox_0" class="virtual_contact" pos="0.018369 0.014801 -0.000872" zaxis="0.045928 0.998945 0" user="0.2"/>
          <site name="vc_f1_prox_1" class="virtual_contact" pos="0.052255 0.013243 -0.000872" zaxis="0.045928 0.998945 0" user="0.2"/>
          <body name="f1_distal" pos="0.07 0 0" euler="0 0 0.6981317" gravcomp="1">
            <inertial pos="0.01956 0.001823 0.000514" mass="0.042" diaginertia="0.00000283 0.0000149 0.000014"/>
            <joint name="f1_dist" class="distal" axis="0 0 1"/>
            <geom name="f1_distal_visual" class="visual" pos="0.0255 0.0023665 0" size="0.0305 0.0083665 0.0115"/>
            <geom name="f1_distal" class="collision" pos="0.0255 0.0023665 0" size="0.0305 0.0083665 0.0115"/>
            <site name="vc_f1_dist_0" class="virtual_contact" pos="0.013265 0.010734 -0.001355" zaxis="0.000087 1 0" user="0.2"/>
            <site name="vc_f1_dist_1" class="virtual_contact" pos="0.047389 0.010731 -0.001355" zaxis="0.000087 1 0" user="0.2"/>
            <site name="vc_f1_tip" class="virtual_contact" pos="0.055975 0.009755 0.000639" zaxis="0.707107 0.707107 0" user="1.0"/>
            <site name="f1_tip" class="fingertip" pos="0.055 0 0"/>
          </body>
        </body>
      </body>

      <!-- F2: GraspIt! chain 1, base (-25, 0, -1) mm; spread axis = +z. -->
      <body name="f2_knuckle" pos="-0.025 0 -0.001" euler="0 0 1.5707963" gravcomp="1">
        <inertial pos="0.03242 0 -0.0151" mass="0.141" diaginertia="0.0000321 0.0000388 0.0000211"/>
        <joint name="f2_spread" class="spread" axis="0 0 1"/>
        <geom name="f2_knuckle_visual" class="visual" pos="0.0472 0 -0.0105" size="0.0172 0.0124 0.023"/>
        <geom name="f2_knuckle" class="collision" pos="0.0472 0 -0.0105" size="0.0172 0.0124 0.023"/>
        <body name="f2_proximal" pos="0.05 0 0" euler="1.5707963 0 0.0872665" gravcomp="1">
          <inertial pos="0.03737 -0.000818 0.00016" mass="0.062" diaginertia="0.00000536 0.0000192 0.0000209"/>
          <joint name="f2_prox" class="proximal" axis="0 0 1"/>
          <geom name="f2_proximal_visual" class="visual" pos="0.035081 0.000954 0" euler="0 0 -0.0459447" size="0.029 0.013064 0.0094"/>
          <geom name="f2_proximal" class="collision" pos="0.035081 0.000954 0" euler="0 0 -0.0459447" size="0.029 0.013064 0.0094"/>
          <site name="vc_f2_prox_0" class="virtual_contact" pos="0.018673 0.014787 -0.000883" zaxis="0.045928 0.998945 0" user="0.2"/>
          <site name="vc_f2_prox_1" class="virtual_contact" pos="0.052606 0.013227 -0.000882" zaxis="0.045928 0.998945 0" user="0.2"/>
          <body name="f2_distal" pos="0.07 0 0" euler="0 0 0.6981317" gravcomp="1">
            <inertial pos="0.01956 0.001823 0.000514" mass="0.042" diaginertia="0.00000283 0.0000149 0.000014"/>
            <joint name="f2_dist" class="distal" axis="0 0 1"/>
            <geom name="f2_distal_visual" class="visual" pos="0.0255 0.0023665 0" size="0.0305 0.0083665 0.0115"/>
            <geom name="f2_distal" class="collision" pos="0.0255 0.0023665 0" size="0.0305 0.0083665 0.0115"/>
            <site name="vc_f2_dist_0" class="virtual_contact" pos="0.012842 0.010734 -0.000846" zaxis="0.000087 1 0" user="0.2"/>
            <site name="vc_f2_dist_1" class="virtual_contact" pos="0.047590 0.010731 -0.000846" zaxis="0.000087 1 0" user="0.2"/>
            <site name="vc_f2_tip" class="virtual_contact" pos="0.055975 0.009755 0.000144" zaxis="0.707107 0.707107 0" user="1.0"/>
            <site name="f2_tip" class="fingertip" pos="0.055 0 0"/>
          </body>
        </body>
      </body>

      <!-- F3: GraspIt! chain 2, base (0, -50, -1) mm rotated -90 about y then -90 about z; no spread. -->
      <body name="f3_proximal" pos="0 -0.05 -0.001" euler="0 -1.5707963 -1.4835299" gravcomp="1">
        <inertial pos="0.03737 -0.000818 0.00016" mass="0.062" diaginertia="0.00000536 0.0000192 0.0000209"/>
        <joint name="f3_prox" class="proximal" axis="0 0 1"/>
        <geom name="f3_proximal_visual" class="visual" pos="0.035081 0.000954 0" euler="0 0 -0.0459447" size="0.029 0.013064 0.0094"/>
        <geom name="f3_proximal" class="collision" pos="0.035081 0.000954 0" euler="0 0 -0.0459447" size="0.029 0.013064 0.0094"/>
        <site name="vc_f3_prox_0" class="virtual_contact" pos="0.018862 0.014778 0" zaxis="0.045928 0.998945 0" user="0.2"/>
        <site name="vc_f3_prox_1" class="virtual_contact" pos="0.050139 0.013340 0" zaxis="0.045928 0.998945 0" user="0.2"/>
        <body name="f3_distal" pos="0.07 0 0" euler="0 0 0.6981317" gravcomp="1">
          <inertial pos="0.01956 0.001823 0.000514" mass="0.042" diaginertia="0.00000283 0.0000149 0.000014"/>
          <joint name="f3_dist" class="distal" axis="0 0 1"/>
          <geom name="f3_distal_visual" class="visual" pos="0.0255 0.0023665 0" size="0.0305 0.0083665 0.0115"/>
          <geom name="f3_distal" class="collision" pos="0.0255 0.0023665 0" size="0.0305 0.0083665 0.0115"/>
          <site name="vc_f3_dist_0" class="virtual_contact" pos="0.014757 0.010733 0" zaxis="0.000087 1 0" user="0.2"/>
          <site name="vc_f3_dist_1" class="virtual_contact" pos="0.049601 0.010730 0" zaxis="0.000087 1 0" user="0.2"/>
          <site name="vc_f3_tip" class="virtual_contact" pos="0.056001 0.009730 0" zaxis="0.781832 0.623490 0" user="1.0"/>
          <site name="f3_tip" class="fingertip" pos="0.055 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>

  <tendon>
    <!-- log 7: spread = mean of the two knuckle angles (kept equal by the equality below). -->
    <fixed class="barrett" name="spread">
      <joint joint="f1_spread" coef="0.5"/>
      <joint joint="f2_spread" coef="0.5"/>
    </fixed>
    <!-- log 8: one motor per finger: closure = 0.75 (proximal + distal), which equals the proximal
         angle while the distal follows at 1/3; 2.46 = 0.75 (2.44 + 0.84) is fully closed. -->
    <fixed class="barrett" name="f1_close">
      <joint joint="f1_prox" coef="0.9"/>
      <joint joint="f1_dist" coef="0.3"/>
    </fixed>
    <fixed class="barrett" name="f2_close">
      <joint joint="f2_prox" coef="0.9"/>
      <joint joint="f2_dist" coef="0.3"/>
    </fixed>
    <fixed class="barrett" name="f3_close">
      <joint joint="f3_prox" coef="0.9"/>
      <joint joint="f3_dist" coef="0.3"/>
    </fixed>
    <!-- log 8: one-sided coupling (the TorqueSwitch): distal >= proximal / 3. The distal may flex
         further once the proximal is stopped (breakaway), never less; a stopped distal stops the
         proximal too, as in GraspIt!'s autoGrasp. -->
    <fixed class="barrett" name="f1_coupling" range="0 0.84" solreflimit="0.004 1">
      <joint joint="f1_dist" coef="1"/>
      <joint joint="f1_prox" coef="-0.33333333"/>
    </fixed>
    <fixed class="barrett" name="f2_coupling" range="0 0.84" solreflimit="0.004 1">
      <joint joint="f2_dist" coef="1"/>
      <joint joint="f2_prox" coef="-0.33333333"/>
    </fixed>
    <fixed class="barrett" name="f3_coupling" range="0 0.84" solreflimit="0.004 1">
      <joint joint="f3_dist" coef="1"/>
      <joint joint="f3_prox" coef="-0.33333333"/>
    </fixed>
  </tendon>

  <equality>
    <joint name="spread_mirror" joint1="f1_spread" joint2="f2_spread" solref="0.004 1"/>
  </equality>

  <actuator>
    <position name="wrist_x" class="wrist_slide" joint="wrist_x"/>
    <position name="wrist_y" class="wrist_slide" joint="wrist_y"/>
    <position name="wrist_z" class="wrist_slide" joint="wrist_z"/>
    <position name="wrist_rx" class="wrist_hinge" joint="wrist_rx"/>
    <position name="wrist_ry" class="wrist_hinge" joint="wrist_ry"/>
    <position name="wrist_rz" class="wrist_hinge" joint="wrist_rz"/>
    <position name="spread" class="barrett" tendon="spread" kp="20" kv="0" ctrlrange="0 3.1415927" forcerange="-10 10"/>
    <position name="f1" class="finger" tendon="f1_close"/>
    <position name="f2" class="finger" tendon="f2_close"/>
    <position name="f3" class="finger" tendon="f3_close"/>
  </actuator>
</mujoco>
