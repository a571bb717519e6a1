// Text-level parsers of the dataset formats (no file system, no OpenCV images, no ROS), so
// that they can be unit-tested and fuzzed on strings:
//  - EuRoC/ASL data.csv (`#timestamp [ns],filename`) and sensor.yaml (`%YAML:1.0`),
//  - IMU CSV files, EuRoC or phone-app style, columns found by their header names,
//  - camera YAML in ROS camera_calibration form,
//  - timestamps written in file names (ns integers or seconds with decimals).
// Every parser is total: any input gives either a result or a one-line error; bad rows are
// reported with their 1-based line number and skipped.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "thin_wire_vo/core/common/camera.h"
#include "thin_wire_vo/core/pipeline/types.h"

namespace twv {

// Problems found while parsing, with line numbers. Only the first kMaxIssues messages are
// kept; the counters always count everything.
struct ParseReport {
  static constexpr size_t kMaxIssues = 50;
  std::vector<std::string> issues;  // "file:line: message"
  int bad_rows = 0;                 // unreadable rows, skipped
  int non_monotonic = 0;            // rows whose stamp is earlier than the previous row's
  int duplicates = 0;               // rows whose stamp equals the previous row's
  void add(const std::string& where, int line, const std::string& msg);
};

// Unit of a timestamp column or file name. kAuto: decide from the text (decimals -> s) and,
// for integers, from the spacing of consecutive stamps.
enum class TimeUnit { kAuto, kS, kMs, kUs, kNs };
double timeUnitToSeconds(TimeUnit u);
// Raw stamp -> s by exact division (so ns stamps from different files convert alike).
long double rawToSeconds(long double raw, TimeUnit u);
const char* timeUnitName(TimeUnit u);

// Parses a decimal number (integer or floating) exactly enough for ns stamps. false if the
// text (surrounding blanks allowed) is not a single finite number.
bool parseNumber(const std::string& text, long double* value, bool* had_fraction);

// Resolves kAuto for a column of raw stamps: integers are ns/us/ms/s, whichever makes the
// median spacing fall into [min_dt_s, max_dt_s] (preferring one that makes them epoch
// stamps of 2001..2096); decimals are seconds.
TimeUnit resolveTimeUnit(const std::vector<long double>& raw, bool any_fraction, double min_dt_s,
                         double max_dt_s);

// ---------------------------------------------------------------------------------------
// EuRoC/ASL
// ---------------------------------------------------------------------------------------
struct EurocImageRow {
  int64_t stamp_ns = 0;
  std::string filename;
  int line = 0;  // 1-based line in data.csv
};
// `#timestamp [ns],filename` rows. Comment/blank lines skipped; bad rows reported.
bool parseEurocImageCsv(const std::string& text, const std::string& where,
                        std::vector<EurocImageRow>* rows, ParseReport* report, std::string* error);

struct EurocSensor {
  std::string sensor_type;  // "camera", "imu", ...
  bool has_T_BS = false;
  Eigen::Isometry3d T_BS = Eigen::Isometry3d::Identity();  // sensor -> body
  bool has_camera = false;  // intrinsics + resolution present (camera sensors)
  CameraModel camera;
  double rate_hz = 0.0;
};
// sensor.yaml of cam0 / imu0 (the `%YAML:1.0` directive is tolerated).
bool parseEurocSensorYaml(const std::string& text, EurocSensor* sensor, std::string* error);

// ---------------------------------------------------------------------------------------
// IMU CSV
// ---------------------------------------------------------------------------------------
// Column layout detected from the header line.
struct ImuCsvLayout {
  char separator = ',';
  int time_col = -1;
  int gyro_col[3] = {-1, -1, -1};
  int accel_col[3] = {-1, -1, -1};
  TimeUnit time_unit = TimeUnit::kAuto;  // from the header ("[ns]", "_s"...) or kAuto
  double gyro_to_radps = 1.0;            // 1 or pi/180 (header says deg)
  double accel_to_mps2 = 1.0;            // 1 or g (header says g)
  size_t num_columns = 0;
};
// Header names understood (case-insensitive, units in [] or () or after '_'):
// time: timestamp, time, t, stamp, ts, timestamp_ns, "#timestamp [ns]" ...
// gyro: gyro_x, gyroX, gx, wx, w_RS_S_x, angular_velocity_x, rot_x, omega_x ...
// accel: acc_x, accelX, ax, a_RS_S_x, linear_acceleration_x ...
// Units: deg / dps -> rad/s; g -> m/s^2; the time unit from ns/us/ms/s.
bool detectImuCsvLayout(const std::string& header_line, ImuCsvLayout* layout, std::string* error);

// Whole file: header line + rows. Samples are returned sorted by time (stable); duplicate
// stamps keep the first sample. Non-monotonic and duplicate rows are reported.
bool parseImuCsv(const std::string& text, const std::string& where, std::vector<ImuSample>* out,
                 ParseReport* report, ImuCsvLayout* layout, std::string* error);

// ---------------------------------------------------------------------------------------
// Camera YAML, camera_calibration / camera_info_manager form:
//   image_width, image_height, camera_matrix: {data: [9]}, distortion_model,
//   distortion_coefficients: {data: [...]}; optional T_cam_imu (16 numbers, row-major,
//   plain list, list of 4 rows, or {data: [...]}), maps IMU-frame points to the camera.
// ---------------------------------------------------------------------------------------
struct CameraYaml {
  CameraModel camera;
  std::string camera_name;
  bool has_T_cam_imu = false;
  Eigen::Isometry3d T_cam_imu = Eigen::Isometry3d::Identity();
};
bool parseCameraCalibrationYaml(const std::string& text, CameraYaml* out, std::string* error);

// Sets the radtan coefficients of *cam from a distortion model name and coefficients
// (plumb_bob / radtan / radial-tangential: 4 or 5; rational_polynomial: 8 with k4..k6 == 0;
// none / empty: all zero). false + reason for models this camera model cannot represent.
bool setDistortion(const std::string& model, const std::vector<double>& d, CameraModel* cam,
                   std::string* error);

// ---------------------------------------------------------------------------------------
// Time from a file name stem: "1583412345123456789" (integer) or "1583412345.123456"
// (decimals). Returns the raw value; resolve the unit over all frames with resolveTimeUnit.
bool parseStampFromStem(const std::string& stem, long double* raw, bool* had_fraction);

// Builds an isometry from 16 row-major numbers; rejects a non-rigid top-left block
// (|R^T R - I| > 1e-3) or a bottom row other than [0 0 0 1]; re-orthonormalises R.
bool isometryFromRowMajor(const std::vector<double>& m, Eigen::Isometry3d* T, std::string* error);

}  // namespace twv
