// libFuzzer target: EuRoC data.csv parser and time-stamp-from-file-name parser.
#include <cstdint>
#include <string>

#include "thin_wire_vo/dataset/parsers.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<twv::EurocImageRow> rows;
  twv::ParseReport rep;
  std::string err;
  if (twv::parseEurocImageCsv(text, "data.csv", &rows, &rep, &err)) {
    for (size_t i = 1; i < rows.size(); ++i)
      if (!(rows[i - 1].stamp_ns < rows[i].stamp_ns)) __builtin_trap();
  } else if (err.empty()) {
    __builtin_trap();
  }
  long double raw;
  bool frac;
  if (twv::parseStampFromStem(text, &raw, &frac)) {
    std::vector<long double> v{raw, raw + 1};
    (void)twv::resolveTimeUnit(v, frac, 1e-3, 5.0);
  }
  return 0;
}
