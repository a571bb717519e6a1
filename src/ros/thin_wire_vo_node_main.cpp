// Standalone node: runs the same VoNodelet class in its own process, on the global callback
// queue (single-threaded spin, so the pipeline is never entered concurrently).
#include <nodelet/nodelet.h>
#include <ros/ros.h>

#include "thin_wire_vo/ros/vo_nodelet.h"

int main(int argc, char** argv) {
  ros::init(argc, argv, "thin_wire_vo");
  // Remappings given on the command line are already applied globally by ros::init.
  nodelet::V_string my_argv(argv + 1, argv + argc);
  thin_wire_vo::VoNodelet node;
  node.init(ros::this_node::getName(), nodelet::M_string(), my_argv);
  ros::spin();
  return 0;
}
