<!-- One chase of `study chase` over ROS: our simulator (curvitrack sim-ros) and the Autopilot
     node on the simulated clock (docs/ros.md):
     roslaunch curvitrack chase.launch speed:=3 sea_state:=calm landing_time:=5 -->
<launch>
  <arg name="study_config" default="" doc="chase study TOML; empty: the study's defaults"/>
  <arg name="attempt" default="0"/>
  <arg name="speed" default="3.0"/>
  <arg name="sea_state" default="vrx-task"/>
  <arg name="landing_time" default="10.0"/>
  <arg name="rate" default="50"/>
  <arg name="real_time_factor" default="1.0" doc="0: lock-step with the autopilot"/>
  <param name="/use_sim_time" value="true"/>
  <node name="curvitrack" pkg="curvitrack" type="autopilot" output="screen">
    <param name="chase_config" value="$(arg study_config)"/>
    <param name="rate" value="$(arg rate)"/>
    <!-- lock-step waits for the ticks of the fixed grid: tick on pose only when paced -->
    <param name="tick_on_pose" value="$(eval arg('real_time_factor') != 0)"/>
  </node>
  <node name="curvitrack_sim" pkg="curvitrack" type="sim" output="screen" required="true"
        args="--config '$(arg study_config)' --attempt $(arg attempt) --speed $(arg speed) --sea-state $(arg sea_state)
              --landing-time $(arg landing_time) --rate $(arg rate)
              --real-time-factor $(arg real_time_factor)"/>
</launch>
