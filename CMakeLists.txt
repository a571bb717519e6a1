cmake_minimum_required(VERSION 3.16)
project(thin_wire_vo)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG")
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-Wall -Wextra)

find_package(catkin REQUIRED COMPONENTS
  roscpp nodelet pluginlib image_transport cv_bridge camera_info_manager
  sensor_msgs geometry_msgs nav_msgs std_msgs std_srvs visualization_msgs diagnostic_msgs
  diagnostic_updater tf2 tf2_ros tf2_eigen rosbag message_generation)
find_package(Eigen3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs videoio)
find_package(yaml-cpp REQUIRED)

add_message_files(FILES WireAlert.msg WireAlertArray.msg TrackingStatus.msg)
generate_messages(DEPENDENCIES std_msgs geometry_msgs)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES thin_wire_vo_nodelet
  CATKIN_DEPENDS roscpp nodelet image_transport cv_bridge sensor_msgs geometry_msgs nav_msgs
                 std_msgs std_srvs visualization_msgs message_runtime
  DEPENDS OpenCV)

enable_testing()

# Core and helper libraries are declared module by module in cmake/targets.cmake, so that
# each stage is its own static library with explicit dependencies.
include(cmake/targets.cmake)
