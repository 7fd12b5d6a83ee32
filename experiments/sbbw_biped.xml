<!--
  Benchmark-only MuJoCo twin of the SBBW body (experiments/benchmark.py): the same planar
  9-DOF tree (hip x, hip z, trunk pitch; hip, knee, ankle per leg), the same segment masses,
  inertias, lengths and COM positions as `sbbw_jax.paper_params().body`, and the same four foot
  contact points (heel and toe of each foot) against a flat floor. It is not a model of the
  paper: there are no muscles or neural control, only a position servo per joint (so the body
  stays in contact for the whole run), joint damping and MuJoCo's soft contacts.

  MuJoCo is z up; the sagittal plane is x-z and every hinge turns about y. The timestep is
  overwritten by the benchmark with the JAX model's dt.
-->
<mujoco model="sbbw_biped">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.0005" gravity="0 0 -9.81" integrator="Euler"/>

  <default>
    <joint type="hinge" axis="0 1 0" damping="30"/>
    <geom contype="0" conaffinity="0" rgba="0.7 0.7 0.8 1"/>
    <position kp="3000" ctrlrange="-1 1"/>
    <default class="contact_point">
      <!-- 1 cm spheres whose bottoms sit on the sole (foot-frame y = -0.0702 m) -->
      <geom type="sphere" size="0.01" contype="1" conaffinity="0" condim="3"
            friction="1.2 0.005 0.0001" rgba="0.9 0.2 0.2 1"/>
    </default>
  </default>

  <worldbody>
    <geom name="floor" type="plane" size="50 1 0.1" contype="0" conaffinity="1"/>
    <light pos="0 -3 3" dir="0 1 -1"/>

    <!-- hip (pelvis) at standing height: thigh 0.441 + shank 0.4428 + ankle 0.0702 m -->
    <body name="trunk" pos="0 0 0.9540">
      <joint name="hip_x" type="slide" axis="1 0 0" damping="0"/>
      <joint name="hip_z" type="slide" axis="0 0 1" damping="0"/>
      <joint name="trunk_pitch" damping="0"/>
      <inertial pos="0 0 0.324" mass="54.24" diaginertia="8.0352 8.0352 8.0352"/>
      <geom type="capsule" fromto="0 0 0 0 0 0.846" size="0.08"/>

      <body name="thigh_right">
        <joint name="hip_right"/>
        <inertial pos="0 0 -0.190953" mass="8.0" diaginertia="0.162311 0.162311 0.162311"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.441" size="0.05"/>
        <body name="shank_right" pos="0 0 -0.441">
          <joint name="knee_right"/>
          <inertial pos="0 0 -0.1917324" mass="3.76" diaginertia="0.0665107 0.0665107 0.0665107"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.4428" size="0.04"/>
          <body name="foot_right" pos="0 0 -0.4428">
            <joint name="ankle_right"/>
            <inertial pos="0.08208 0 -0.0351" mass="1.2" diaginertia="0.00128978 0.00128978 0.00128978"/>
            <geom type="capsule" fromto="-0.05472 0 -0.06 0.21888 0 -0.06" size="0.01"/>
            <geom name="heel_right" class="contact_point" pos="-0.05472 0 -0.0602"/>
            <geom name="toe_right" class="contact_point" pos="0.21888 0 -0.0602"/>
          </body>
        </body>
      </body>

      <body name="thigh_left">
        <joint name="hip_left"/>
        <inertial pos="0 0 -0.190953" mass="8.0" diaginertia="0.162311 0.162311 0.162311"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.441" size="0.05"/>
        <body name="shank_left" pos="0 0 -0.441">
          <joint name="knee_left"/>
          <inertial pos="0 0 -0.1917324" mass="3.76" diaginertia="0.0665107 0.0665107 0.0665107"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.4428" size="0.04"/>
          <body name="foot_left" pos="0 0 -0.4428">
            <joint name="ankle_left"/>
            <inertial pos="0.08208 0 -0.0351" mass="1.2" diaginertia="0.00128978 0.00128978 0.00128978"/>
            <geom type="capsule" fromto="-0.05472 0 -0.06 0.21888 0 -0.06" size="0.01"/>
            <geom name="heel_left" class="contact_point" pos="-0.05472 0 -0.0602"/>
            <geom name="toe_left" class="contact_point" pos="0.21888 0 -0.0602"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position joint="hip_right"/>
    <position joint="knee_right"/>
    <position joint="ankle_right"/>
    <position joint="hip_left"/>
    <position joint="knee_left"/>
    <position joint="ankle_left"/>
  </actuator>
</mujoco>
