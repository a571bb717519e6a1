<?xml version="1.0"?>
<!--
  Thin-wire detector (edge-based VO + wire alerts).

  Live camera, nodelet in a manager of its own:
    roslaunch thin_wire_vo thin_wire_vo.launch image:=/camera/image_raw imu:=/imu/data
  Inside a camera driver's nodelet manager (zero-copy images):
    roslaunch thin_wire_vo thin_wire_vo.launch manager:=/camera/camera_nodelet_manager image:=/camera/image_raw
  As a plain node (no nodelet manager):
    roslaunch thin_wire_vo thin_wire_vo.launch standalone:=true image:=/camera/image_raw

  camera_info: the image_transport CameraSubscriber takes camera_info from the image topic's
  namespace (image:=/a/b/image_raw -> /a/b/camera_info). When the driver publishes it
  elsewhere, pass camera_info:=/some/topic: the launch file then remaps that derived name
  (/a/b/camera_info) to the given topic for the detector only, so no relay node is needed.

  Parameters: every pipeline parameter is read from the private namespace (config:=FILE is
  rosparam-loaded there, layout of config/default.yaml), plus the ROS-only ones below.
-->
<launch>
  <arg name="image" default="image" doc="image topic (sensor_msgs/Image; mono8, mono16, rgb8, bgr8, rgba8, bgra8)"/>
  <arg name="camera_info" default="" doc="camera_info topic; empty = camera_info beside the image topic"/>
  <arg name="imu" default="imu" doc="IMU topic (sensor_msgs/Imu)"/>
  <arg name="config" default="$(find thin_wire_vo)/config/default.yaml" doc="pipeline parameters (YAML)"/>
  <arg name="manager" default="" doc="nodelet manager to load into; empty = start our own"/>
  <arg name="standalone" default="false" doc="run thin_wire_vo_node instead of a nodelet"/>
  <arg name="name" default="thin_wire_vo" doc="node / nodelet name (= private namespace of the outputs)"/>
  <arg name="use_imu" default="" doc="true/false: subscribe to and fuse the IMU (visual-only without samples); empty = general/use_imu of the config"/>
  <arg name="base_frame" default="" doc="child frame of odom in tf and odometry; empty = the image frame_id"/>
  <arg name="odom_frame" default="odom"/>
  <arg name="publish_tf" default="true"/>
  <arg name="imu_time_offset_s" default="0.0" doc="s, IMU clock minus camera clock (t_imu = t_cam + offset); sets ~imu/time_offset_s"/>
  <arg name="output" default="screen"/>

  <arg name="_own_manager" value="$(eval str(arg('manager')) == '' and not arg('standalone'))"/>
  <arg name="_manager" value="$(eval str(arg('manager')) if str(arg('manager')) else arg('name') + '_manager')"/>
  <!-- Name the CameraSubscriber derives for camera_info from the image topic. -->
  <arg name="_derived_info" value="$(eval '/'.join(str(arg('image')).split('/')[:-1]) + '/camera_info' if '/' in str(arg('image')) else 'camera_info')"/>
  <arg name="_remap_info" value="$(eval str(arg('camera_info')) != '')"/>

  <node if="$(arg _own_manager)" pkg="nodelet" type="nodelet" name="$(arg _manager)"
        args="manager" output="$(arg output)"/>

  <!-- Nodelet (default). -no-bond: Debian's nodelet aborts when a bonded nodelet is torn down. -->
  <node unless="$(arg standalone)" pkg="nodelet" type="nodelet" name="$(arg name)"
        args="load thin_wire_vo/VoNodelet $(arg _manager) --no-bond" output="$(arg output)">
    <rosparam command="load" file="$(arg config)"/>
    <param if="$(eval str(arg('use_imu')) != '')" name="use_imu" value="$(arg use_imu)"/>
    <param name="base_frame" value="$(arg base_frame)"/>
    <param name="odom_frame" value="$(arg odom_frame)"/>
    <param name="publish_tf" value="$(arg publish_tf)"/>
    <param name="imu/time_offset_s" value="$(arg imu_time_offset_s)"/>
    <remap from="image" to="$(arg image)"/>
    <remap if="$(arg _remap_info)" from="$(arg _derived_info)" to="$(arg camera_info)"/>
    <remap from="imu" to="$(arg imu)"/>
  </node>

  <!-- Standalone node: same class, own process. -->
  <node if="$(arg standalone)" pkg="thin_wire_vo" type="thin_wire_vo_node" name="$(arg name)"
        output="$(arg output)">
    <rosparam command="load" file="$(arg config)"/>
    <param if="$(eval str(arg('use_imu')) != '')" name="use_imu" value="$(arg use_imu)"/>
    <param name="base_frame" value="$(arg base_frame)"/>
    <param name="odom_frame" value="$(arg odom_frame)"/>
    <param name="publish_tf" value="$(arg publish_tf)"/>
    <param name="imu/time_offset_s" value="$(arg imu_time_offset_s)"/>
    <remap from="image" to="$(arg image)"/>
    <remap if="$(arg _remap_info)" from="$(arg _derived_info)" to="$(arg camera_info)"/>
    <remap from="imu" to="$(arg imu)"/>
  </node>
</launch>
