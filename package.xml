<?xml version="1.0"?>
<package format="2">
  <name>thin_wire_vo</name>
  <version>0.1.0</version>
  <description>
    Edge-based monocular visual(-inertial) odometry (after REBVO) that detects thin hanging
    wires at head and torso height and alerts a blind pedestrian, online, in metres.
  </description>
  <maintainer email="dev@thin-wire-vo.invalid">thin_wire_vo developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>

  <depend>roscpp</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>image_transport</depend>
  <depend>cv_bridge</depend>
  <depend>camera_info_manager</depend>
  <depend>sensor_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>visualization_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>diagnostic_updater</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_eigen</depend>
  <depend>rosbag</depend>
  <depend>eigen</depend>
  <depend>libopencv-dev</depend>
  <depend>yaml-cpp</depend>
  <build_depend>libasound2-dev</build_depend>  <!-- alert_cues: optional, libasound is dlopened -->
  <exec_depend>rviz</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
