// libFuzzer target: IMU CSV parser (header detection, units, rows). Built and run by
// bench/fuzz_readers.sh with clang -fsanitize=fuzzer,address,undefined; not part of the
// CMake build.
#include <cmath>
#include <cstdint>
#include <string>

#include "thin_wire_vo/dataset/parsers.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<twv::ImuSample> out;
  twv::ParseReport rep;
  twv::ImuCsvLayout layout;
  std::string err;
  if (twv::parseImuCsv(text, "fuzz.csv", &out, &rep, &layout, &err)) {
    // Invariants: sorted strictly increasing finite stamps, finite values.
    for (size_t i = 0; i < out.size(); ++i) {
      if (!std::isfinite(out[i].t) || !out[i].gyro.allFinite() || !out[i].accel.allFinite())
        __builtin_trap();
      if (i > 0 && !(out[i - 1].t < out[i].t)) __builtin_trap();
    }
    if (rep.issues.size() > twv::ParseReport::kMaxIssues) __builtin_trap();
  } else if (err.empty()) {
    __builtin_trap();  // failure without a reason
  }
  return 0;
}
