<?xml version="1.0"?>
<!--
  Live: camera_node (V4L2 camera or a video file) + the detector (+ audio cues, + rviz).
    roslaunch thin_wire_vo live.launch device:=0 imu:=/imu/data \
        camera_info_url:=file:///path/to/my_camera.yaml [rviz:=true] [cues:=true]
  The camera publishes /camera/image_raw and /camera/camera_info (namespace `camera`);
  the detector listens there and on `imu` (sensor_msgs/Imu; use_imu:=false without one).
  Calibration: camera_calibration YAML (config/camera_example.yaml is an example for a
  640x480 webcam; a calibration of another size with the same aspect ratio is scaled).
-->
<launch>
  <arg name="device" default="0" doc="V4L2 index, /dev/videoN or a video file"/>
  <arg name="camera_info_url" default="file://$(find thin_wire_vo)/config/camera_example.yaml"
       doc="calibration (file:// or package:// URL, camera_calibration YAML)"/>
  <arg name="fps" default="30" doc="frame rate, Hz (0 = device default / the file's rate)"/>
  <arg name="width" default="640"/>
  <arg name="height" default="480"/>
  <arg name="fourcc" default="" doc="V4L2 pixel format, e.g. MJPG (needed by many webcams above 640x480)"/>
  <arg name="encoding" default="bgr8" doc="bgr8 or mono8"/>
  <arg name="frame_id" default="camera_optical"/>
  <arg name="loop" default="false" doc="a video file: start again at its end"/>
  <arg name="camera" default="camera" doc="namespace of image_raw / camera_info"/>
  <arg name="imu" default="/imu/data" doc="IMU topic (sensor_msgs/Imu)"/>
  <arg name="use_imu" default="" doc="true/false; empty = general/use_imu of the config"/>
  <arg name="imu_time_offset_s" default="0.0"/>
  <arg name="base_frame" default=""/>
  <arg name="config" default="$(find thin_wire_vo)/config/default.yaml"/>
  <arg name="standalone" default="false" doc="detector as a plain node instead of a nodelet"/>
  <arg name="cues" default="false" doc="audio cues (alert_cues) on the default sound device"/>
  <arg name="cues_wav" default="" doc="write the cues to this WAV file instead of playing them"/>
  <arg name="rviz" default="false"/>
  <arg name="output" default="screen"/>

  <node pkg="thin_wire_vo" type="camera_node" name="camera_node" ns="$(arg camera)"
        output="$(arg output)" required="true">
    <param name="device" value="$(arg device)" type="str"/>
    <param name="camera_info_url" value="$(arg camera_info_url)"/>
    <param name="fps" value="$(arg fps)" type="double"/>
    <param name="width" value="$(arg width)"/>
    <param name="height" value="$(arg height)"/>
    <param name="fourcc" value="$(arg fourcc)" type="str"/>
    <param name="encoding" value="$(arg encoding)"/>
    <param name="frame_id" value="$(arg frame_id)"/>
    <param name="loop" value="$(arg loop)"/>
  </node>

  <include file="$(find thin_wire_vo)/launch/thin_wire_vo.launch">
    <arg name="image" value="/$(arg camera)/image_raw"/>
    <arg name="camera_info" value="/$(arg camera)/camera_info"/>
    <arg name="imu" value="$(arg imu)"/>
    <arg name="use_imu" value="$(arg use_imu)"/>
    <arg name="imu_time_offset_s" value="$(arg imu_time_offset_s)"/>
    <arg name="base_frame" value="$(arg base_frame)"/>
    <arg name="config" value="$(arg config)"/>
    <arg name="standalone" value="$(arg standalone)"/>
    <arg name="output" value="$(arg output)"/>
  </include>

  <node if="$(eval arg('cues') or str(arg('cues_wav')) != '')" pkg="thin_wire_vo"
        type="alert_cues" name="alert_cues" output="$(arg output)">
    <remap from="alerts" to="/thin_wire_vo/alerts"/>
    <param name="wav_out" value="$(arg cues_wav)" type="str"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz"
        args="-d $(find thin_wire_vo)/rviz/thin_wire_vo.rviz"/>
</launch>
