<!-- A small musculoskeletal arm written for the importer tests: default classes,
     angles in degrees, euler/axisangle/xyaxes orientations, sphere and cylinder wrapping. -->
<mujoco model="two_link_arm">
  <compiler angle="degree" eulerseq="zyx"/>
  <option timestep="0.002"/>
  <default>
    <joint damping="0.5" armature="0.01" limited="true"/>
    <geom rgba="0.8 0.7 0.6 1" friction="0.9 0.01 0.001"/>
    <site size="0.008" rgba="0 1 0 1"/>
    <default class="wrap">
      <geom contype="0" conaffinity="0" group="5" rgba="0 0 1 0.4"/>
    </default>
    <muscle ctrllimited="true" ctrlrange="0 1"/>
  </default>
  <worldbody>
    <camera name="side" pos="0 -1.5 0.4" xyaxes="1 0 0 0 0.2 1"/>
    <body name="upper" pos="0 0 0.8" euler="10 0 5">
      <joint name="shoulder" type="hinge" axis="0 1 0" range="-90 60" stiffness="2" springref="10"/>
      <geom name="upper_bone" type="capsule" fromto="0 0 0 0 0 -0.3" size="0.025"/>
      <geom name="shoulder_wrap" class="wrap" type="sphere" size="0.04"/>
      <site name="side_shoulder" pos="0.08 0 0"/>
      <site name="biceps_origin" pos="0.03 0 0.05"/>
      <site name="triceps_origin" pos="-0.03 0 -0.05"/>
      <body name="fore" pos="0 0 -0.3" axisangle="1 0 0 15">
        <joint name="elbow" type="hinge" axis="0 1 0" range="0 140"/>
        <geom name="fore_bone" type="capsule" size="0.02 0.12" pos="0 0 -0.12" mass="0.7"/>
        <geom name="elbow_wrap" class="wrap" type="cylinder" size="0.03 0.05" quat="0.7071068 0.7071068 0 0"/>
        <site name="side_elbow" pos="-0.06 0 0"/>
        <site name="biceps_insertion" pos="0.02 0 -0.06"/>
        <site name="triceps_insertion" pos="-0.02 0 0.03"/>
      </body>
    </body>
  </worldbody>
  <tendon>
    <spatial name="biceps_path" width="0.004">
      <site site="biceps_origin"/>
      <geom geom="shoulder_wrap" sidesite="side_shoulder"/>
      <site site="biceps_insertion"/>
    </spatial>
    <spatial name="triceps">
      <site site="triceps_origin"/>
      <geom geom="elbow_wrap" sidesite="side_elbow"/>
      <site site="triceps_insertion"/>
    </spatial>
  </tendon>
  <actuator>
    <muscle name="biceps" tendon="biceps_path" force="300" lengthrange="0.2 0.45" lmin="0.6"/>
    <muscle name="triceps" tendon="triceps" force="400" lengthrange="0.25 0.4" timeconst="0.02 0.06"/>
  </actuator>
</mujoco>
