<?xml version="1.0"?>
<!--
  Replays a recorded walk through the detector (+ rviz):
    roslaunch thin_wire_vo replay.launch input:=/path/walk.bag [rviz:=true] [rate:=1.0]
  input: a rosbag (image, camera_info and IMU topics found by type; override with
  image_topic/camera_info_topic/imu_topic), an EuRoC/ASL folder, or a phone recording folder.
  The player publishes image, camera_info, imu and /clock where the detector listens, so no
  remapping is needed. The launch ends when the player reaches the end of the data.
-->
<launch>
  <arg name="input" doc="rosbag, EuRoC/ASL folder or phone-recording folder"/>
  <arg name="rate" default="1.0" doc="playback speed factor (0 = as fast as possible)"/>
  <arg name="rviz" default="false"/>
  <arg name="config" default="$(find thin_wire_vo)/config/default.yaml"/>
  <arg name="use_imu" default="true"/>
  <arg name="start" default="0.0"/>
  <arg name="duration" default="0.0"/>
  <arg name="loop" default="false"/>
  <arg name="image_topic" default=""/>
  <arg name="camera_info_topic" default=""/>
  <arg name="imu_topic" default=""/>
  <arg name="record_dir" default="" doc="if set, write trajectory.tum, alerts.csv, timing.csv there"/>
  <arg name="print_alerts" default="true" doc="print alerts as spoken sentences"/>
  <arg name="output" default="screen"/>

  <param name="use_sim_time" value="true"/>

  <include file="$(find thin_wire_vo)/launch/thin_wire_vo.launch">
    <arg name="image" value="image"/>
    <arg name="imu" value="imu"/>
    <arg name="config" value="$(arg config)"/>
    <arg name="use_imu" value="$(arg use_imu)"/>
    <arg name="output" value="$(arg output)"/>
  </include>

  <node pkg="thin_wire_vo" type="dataset_player" name="dataset_player" required="true"
        output="$(arg output)">
    <param name="input" value="$(arg input)"/>
    <param name="rate" value="$(arg rate)"/>
    <param name="start" value="$(arg start)"/>
    <param name="duration" value="$(arg duration)"/>
    <param name="loop" value="$(arg loop)"/>
    <param name="use_imu" value="$(arg use_imu)"/>
    <param name="image_topic" value="$(arg image_topic)"/>
    <param name="camera_info_topic" value="$(arg camera_info_topic)"/>
    <param name="imu_topic" value="$(arg imu_topic)"/>
    <param name="wait_for_subscriber" value="10.0"/>
  </node>

  <node if="$(eval record_dir != '')" pkg="thin_wire_vo" type="record_run.py" name="record_run"
        args="$(arg record_dir)" output="$(arg output)"/>
  <node if="$(arg print_alerts)" pkg="thin_wire_vo" type="print_alerts.py" name="print_alerts"
        args="/thin_wire_vo/alerts" output="screen"/>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find thin_wire_vo)/rviz/thin_wire_vo.rviz"/>
</launch>
