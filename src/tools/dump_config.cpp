// Prints every pipeline parameter with its default and documentation as YAML
// (the source of config/default.yaml). Usage: dump_config [--config YAML]
#include <cstring>
#include <iostream>

#include "thin_wire_vo/config/config.h"

int main(int argc, char** argv) {
  twv::PipelineParams params;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h")) {
      std::cout << "usage: dump_config [--config YAML]\n"
                   "Prints all thin_wire_vo pipeline parameters (defaults, or as overridden by\n"
                   "YAML) with their documentation, in the layout of config/default.yaml.\n";
      return 0;
    }
    if (!std::strcmp(argv[i], "--config") && i + 1 < argc) {
      std::string err;
      if (!twv::loadParamsYaml(argv[++i], &params, &err)) {
        std::cerr << "dump_config: " << err << "\n";
        return 1;
      }
    } else {
      std::cerr << "dump_config: unknown argument '" << argv[i] << "' (see --help)\n";
      return 1;
    }
  }
  std::cout << twv::dumpParamsYaml(params);
  return 0;
}
