// YAML <-> SceneConfig for synth_walk (yaml-cpp lives in the tool, not in core).
#pragma once

#include <string>

#include "thin_wire_vo/core/synth/scene_config.h"

namespace twv::synth {

// Reads a scene file. Optional `base: <built-in name>` starts from that scene drawn with
// the seed (seed_override if >= 0, else the file's `seed`, else 0); every other key
// overrides one parameter ("group: {key: value}"), `wires:` replaces the wire list.
// Unknown keys are errors. *frames gets the file's `frames` (0 if absent).
bool loadSceneYaml(const std::string& path, long long seed_override, SceneConfig* out, int* frames,
                   std::string* error);

// Every parameter (re-loadable: loading it gives back the same configuration).
std::string sceneToYaml(const SceneConfig& config, int frames);

}  // namespace twv::synth
