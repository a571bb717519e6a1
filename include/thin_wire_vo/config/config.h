// Loading PipelineParams from YAML (config/default.yaml layout: groups of key: value).
#pragma once

#include <string>
#include <vector>

#include "thin_wire_vo/core/pipeline/pipeline.h"

namespace twv {

// Reads the file and overrides the fields it names. Unknown keys are an error (typos must
// not silently fall back to defaults). Returns false with a one-line reason.
bool loadParamsYaml(const std::string& path, PipelineParams* params, std::string* error);
// Same from a YAML string.
bool loadParamsYamlString(const std::string& yaml, PipelineParams* params, std::string* error);
// All parameter names ("group/name") in visiting order.
std::vector<std::string> paramNames(PipelineParams& params);
// Dumps the parameters as YAML with their documentation as comments.
std::string dumpParamsYaml(PipelineParams& params);

}  // namespace twv
