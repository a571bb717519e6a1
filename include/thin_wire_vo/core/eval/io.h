// Readers of the run/ground-truth text files scored by `evaluate` (formats: DESIGN.md).
// Each returns false with a one-line reason (file:line) on unreadable or malformed input.
#pragma once

#include <string>
#include <vector>

#include "thin_wire_vo/core/eval/trajectory_metrics.h"
#include "thin_wire_vo/core/eval/wire_metrics.h"

namespace twv {
namespace eval {

// `t tx ty tz qx qy qz qw`, '#' comments and blank lines skipped; rows sorted by t,
// quaternions normalised.
bool readTum(const std::string& path, Trajectory* out, std::string* error);

// alerts.csv with a header naming the columns t,id,level,distance,... (order free, extra
// columns ignored). A file with just the header is valid (no alerts).
bool readAlertsCsv(const std::string& path, std::vector<AlertRow>* out, std::string* error);

// timing.csv: header of column names, one numeric row per frame (ms per stage).
struct TimingTable {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  int column(const std::string& name) const;  // -1 if absent
  std::vector<double> values(int col) const;  // finite values of one column
};
bool readTimingCsv(const std::string& path, TimingTable* out, std::string* error);

// EuRoC/ASL data.csv (`#timestamp [ns],...`) -> stamps in s, sorted.
bool readEurocStamps(const std::string& path, std::vector<double>* stamps_s, std::string* error);

bool fileExists(const std::string& path);
bool dirExists(const std::string& path);

}  // namespace eval
}  // namespace twv
