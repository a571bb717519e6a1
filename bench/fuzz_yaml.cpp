// libFuzzer target: EuRoC sensor.yaml and camera_calibration YAML parsers (yaml-cpp).
#include <cstdint>
#include <string>

#include "thin_wire_vo/dataset/parsers.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::string err;
  twv::EurocSensor s;
  if (twv::parseEurocSensorYaml(text, &s, &err)) {
    if (s.has_camera && !s.camera.valid()) __builtin_trap();
  } else if (err.empty()) {
    __builtin_trap();
  }
  twv::CameraYaml c;
  err.clear();
  if (twv::parseCameraCalibrationYaml(text, &c, &err)) {
    if (!c.camera.valid()) __builtin_trap();
  } else if (err.empty()) {
    __builtin_trap();
  }
  return 0;
}
