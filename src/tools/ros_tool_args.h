// Command-line handling shared by the ROS tools that take their settings as ROS
// parameters (alert_cues, camera_node): only --help is an option; any other --option is an
// error (ROS remappings like name:=value and __name:=... pass through to ros::init).
#pragma once

#include <cstdio>
#include <string>

namespace twv {

// Returns -1 to go on, else the exit status: 0 after printing the help, 2 on a bad option.
inline int handleRosToolArgs(int argc, char** argv, const char* tool, void (*print_help)()) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      print_help();
      return 0;
    }
    if (a.rfind("--", 0) == 0) {
      std::fprintf(stderr, "%s: unknown option %s (see --help)\n", tool, a.c_str());
      return 2;
    }
  }
  return -1;
}

}  // namespace twv
