# ---------------------------------------------------------------------------------------
# Core (ROS-free: Eigen + OpenCV only). One folder per stage: src/core/<stage>/*.cpp,
# headers in include/thin_wire_vo/core/<stage>/. A stage without sources yet is an
# INTERFACE library so dependants still configure.
# ---------------------------------------------------------------------------------------
set(TWV_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/include)

function(twv_library name dir)
  cmake_parse_arguments(A "" "" "DEPS;SYSINC" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  if(srcs)
    add_library(${name} STATIC ${srcs})
    set(scope PUBLIC)
  else()
    add_library(${name} INTERFACE)
    set(scope INTERFACE)
  endif()
  target_include_directories(${name} ${scope} ${TWV_INCLUDE})
  target_include_directories(${name} SYSTEM ${scope} ${EIGEN3_INCLUDE_DIR} ${OpenCV_INCLUDE_DIRS} ${A_SYSINC})
  target_link_libraries(${name} ${scope} ${A_DEPS} ${OpenCV_LIBS})
endfunction()

twv_library(twv_common   src/core/common)
twv_library(twv_edges    src/core/edges    DEPS twv_common)
twv_library(twv_tracking src/core/tracking DEPS twv_common)
twv_library(twv_mapping  src/core/mapping  DEPS twv_common)
twv_library(twv_imu      src/core/imu      DEPS twv_common)
twv_library(twv_wires    src/core/wires    DEPS twv_common)
twv_library(twv_pipeline src/core/pipeline DEPS twv_edges twv_tracking twv_mapping twv_imu twv_wires)
twv_library(twv_synth    src/core/synth    DEPS twv_common)
twv_library(twv_eval     src/core/eval     DEPS twv_common)

# Non-core helpers (may use yaml-cpp / rosbag, never the ROS runtime).
twv_library(twv_config   src/config        DEPS twv_pipeline yaml-cpp)
twv_library(twv_dataset  src/dataset       DEPS twv_common twv_pipeline yaml-cpp ${catkin_LIBRARIES}
            SYSINC ${catkin_INCLUDE_DIRS} ${CATKIN_DEVEL_PREFIX}/include)
add_dependencies(twv_dataset ${PROJECT_NAME}_generate_messages_cpp)

# ---------------------------------------------------------------------------------------
# ROS layer: the nodelet library and the standalone node (src/ros).
# ---------------------------------------------------------------------------------------
file(GLOB TWV_ROS_SRCS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/ros/*.cpp)
list(FILTER TWV_ROS_SRCS EXCLUDE REGEX ".*_main\\.cpp$")
if(TWV_ROS_SRCS)
  add_library(thin_wire_vo_nodelet SHARED ${TWV_ROS_SRCS})
  target_include_directories(thin_wire_vo_nodelet PUBLIC ${TWV_INCLUDE} ${CATKIN_DEVEL_PREFIX}/include)
  target_include_directories(thin_wire_vo_nodelet SYSTEM PUBLIC ${catkin_INCLUDE_DIRS})
  target_link_libraries(thin_wire_vo_nodelet twv_pipeline twv_config ${catkin_LIBRARIES})
  add_dependencies(thin_wire_vo_nodelet ${PROJECT_NAME}_generate_messages_cpp)
  install(TARGETS thin_wire_vo_nodelet
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
endif()
file(GLOB TWV_ROS_MAINS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/ros/*_main.cpp)
foreach(main ${TWV_ROS_MAINS})
  get_filename_component(n ${main} NAME_WE)
  string(REGEX REPLACE "_main$" "" n ${n})
  add_executable(${n} ${main})
  target_link_libraries(${n} thin_wire_vo_nodelet ${catkin_LIBRARIES})
  install(TARGETS ${n} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()

# ---------------------------------------------------------------------------------------
# Tools: src/tools/<name>.cpp -> executable <name> (rosrun thin_wire_vo <name>).
# Their dependencies are listed here; a tool whose source does not exist yet is skipped.
# ---------------------------------------------------------------------------------------
set(TWV_ALL_CORE twv_pipeline twv_config twv_synth twv_eval)
function(twv_tool name)
  cmake_parse_arguments(A "" "" "DEPS" ${ARGN})
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/src/tools/${name}.cpp)
  if(EXISTS ${src})
    file(GLOB extra CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/tools/${name}/*.cpp)
    add_executable(${name} ${src} ${extra})
    target_include_directories(${name} PRIVATE ${TWV_INCLUDE} ${CATKIN_DEVEL_PREFIX}/include)
    target_include_directories(${name} SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
    target_link_libraries(${name} ${A_DEPS})
    add_dependencies(${name} ${PROJECT_NAME}_generate_messages_cpp)
    install(TARGETS ${name} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  endif()
endfunction()

twv_tool(edge_image      DEPS twv_edges twv_config)
twv_tool(dump_config     DEPS twv_config)
twv_tool(synth_walk      DEPS twv_synth yaml-cpp ${catkin_LIBRARIES})
twv_tool(evaluate        DEPS twv_eval yaml-cpp)
twv_tool(process_dataset DEPS twv_pipeline twv_config twv_dataset twv_eval)
twv_tool(dataset_player  DEPS twv_dataset twv_config ${catkin_LIBRARIES})
twv_tool(camera_node     DEPS ${catkin_LIBRARIES})
twv_tool(alert_cues      DEPS ${catkin_LIBRARIES})

# ---------------------------------------------------------------------------------------
# Tests (ctest). test/core/<stage>/*.cpp -> gtest executable test_<stage>, linked to the
# stage library twv_<stage> (and the config loader). test/ros/*.test -> rostest.
# ---------------------------------------------------------------------------------------
find_package(GTest REQUIRED)
file(GLOB TWV_TEST_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/test/core/*)
foreach(dir ${TWV_TEST_DIRS})
  if(IS_DIRECTORY ${dir})
    get_filename_component(stage ${dir} NAME)
    file(GLOB tsrcs CONFIGURE_DEPENDS ${dir}/*.cpp)
    if(tsrcs AND TARGET twv_${stage})
      add_executable(test_${stage} ${tsrcs})
      target_link_libraries(test_${stage} twv_${stage} twv_config GTest::gtest GTest::gtest_main pthread)
      target_compile_definitions(test_${stage} PRIVATE
        TWV_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}" TWV_BINARY_DIR="${CMAKE_BINARY_DIR}")
      add_test(NAME test_${stage} COMMAND test_${stage})
    endif()
  endif()
endforeach()

file(GLOB TWV_ROSTESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/ros/*.test)
foreach(t ${TWV_ROSTESTS})
  get_filename_component(n ${t} NAME_WE)
  add_test(NAME rostest_${n}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/scripts/run_rostest.sh ${CMAKE_BINARY_DIR} ${t})
  set_tests_properties(rostest_${n} PROPERTIES TIMEOUT 240)
endforeach()
# gtest of the ROS layer's message conversions (no ROS master): test/ros/*_test.cpp.
file(GLOB TWV_ROS_GTESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/ros/*_test.cpp)
if(TWV_ROS_GTESTS AND TARGET thin_wire_vo_nodelet)
  add_executable(test_ros_conversions ${TWV_ROS_GTESTS})
  target_link_libraries(test_ros_conversions thin_wire_vo_nodelet GTest::gtest GTest::gtest_main pthread)
  add_test(NAME test_ros_conversions COMMAND test_ros_conversions)
endif()
# Python/shell tests for tools: test/tools/*.sh|*.py, run with the build dir as argument.
file(GLOB TWV_TOOL_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/tools/test_*)
foreach(t ${TWV_TOOL_TESTS})
  get_filename_component(n ${t} NAME_WE)
  add_test(NAME tool_${n} COMMAND ${t} ${CMAKE_BINARY_DIR})
  set_tests_properties(tool_${n} PROPERTIES TIMEOUT 600)
endforeach()

# ---------------------------------------------------------------------------------------
# Benchmarks (not tests): bench/bench_*.cpp, Google Benchmark.
# ---------------------------------------------------------------------------------------
find_package(benchmark REQUIRED)
file(GLOB TWV_BENCHES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/bench_*.cpp)
foreach(b ${TWV_BENCHES})
  get_filename_component(n ${b} NAME_WE)
  add_executable(${n} ${b})
  target_link_libraries(${n} ${TWV_ALL_CORE} benchmark::benchmark pthread)
  target_compile_definitions(${n} PRIVATE TWV_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
endforeach()

install(DIRECTORY launch config rviz DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
