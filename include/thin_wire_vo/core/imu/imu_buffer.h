// Time-sorted, bounded store of IMU samples with input hygiene, interpolation at arbitrary
// instants and preintegration between two (camera) stamps.
//
// Hygiene on insert: non-finite samples are dropped and counted; samples within
// duplicate_tolerance_s of a stored stamp are dropped as duplicates; out-of-order samples are
// inserted in place; samples older than the buffer window are dropped (a long run of them is
// taken as a clock jump backwards and clears the buffer). Saturated samples are kept but
// flagged: by the configured limits, or as clipped plateaus (clip_run_samples equal values in
// a row above clip_min_*).
#pragma once

#include <cstdint>
#include <deque>

#include "thin_wire_vo/core/imu/imu_delta.h"
#include "thin_wire_vo/core/imu/imu_params.h"
#include "thin_wire_vo/core/pipeline/types.h"

namespace twv {

enum ImuFlags : uint8_t { kImuGyroSaturated = 1, kImuAccelSaturated = 2 };

struct StoredImu {
  ImuSample s;
  uint8_t flags = 0;  // ImuFlags
};

struct ImuBufferStats {
  long inserted = 0;           // accepted samples (in order or not)
  long out_of_order = 0;       // accepted but older than the newest stored sample
  long dropped_nonfinite = 0;  // NaN/Inf in the stamp, gyro or accel
  long dropped_duplicate = 0;  // same stamp as a stored sample
  long dropped_too_old = 0;    // older than the buffer window
  long gyro_saturated = 0;     // samples flagged (limit or plateau)
  long accel_saturated = 0;
  long clock_resets = 0;  // buffer cleared after a clock jump backwards
  long dropped() const { return dropped_nonfinite + dropped_duplicate + dropped_too_old; }
};

class ImuBuffer {
 public:
  enum class Insert { kAdded, kNonFinite, kDuplicate, kTooOld };

  explicit ImuBuffer(const ImuParams& params = ImuParams());

  Insert insert(const ImuSample& s);
  void clear();  // samples only; stats are kept

  bool empty() const { return buf_.empty(); }
  size_t size() const { return buf_.size(); }
  double oldestImu() const;  // s, IMU clock; NaN if empty
  double newestImu() const;
  const std::deque<StoredImu>& samples() const { return buf_; }
  const ImuBufferStats& stats() const { return stats_; }
  const ImuParams& params() const { return p_; }

  // Camera clock -> IMU clock.
  double toImuTime(double t_cam) const { return t_cam + p_.time_offset_s; }

  // Linearly interpolated sample at t_imu (flags: OR of the two neighbours). Within
  // max_extrapolation_s of either end the end sample is held. false if unavailable or if the
  // bracketing samples are farther apart than gap_threshold_s.
  bool interpolate(double t_imu, ImuSample* out, uint8_t* flags = nullptr) const;

  // Preintegration between two camera stamps (converted with time_offset_s), using the given
  // biases. Status kOk only if the data covers the interval without gaps.
  ImuDelta integrate(double t0_cam, double t1_cam,
                     const Eigen::Vector3d& bias_gyro = Eigen::Vector3d::Zero(),
                     const Eigen::Vector3d& bias_accel = Eigen::Vector3d::Zero()) const;
  // Same on the IMU clock.
  ImuDelta integrateImuTime(double t0_imu, double t1_imu, const Eigen::Vector3d& bias_gyro,
                            const Eigen::Vector3d& bias_accel) const;

  // Index range [first, last) of samples with t0_imu <= t <= t1_imu.
  std::pair<size_t, size_t> range(double t0_imu, double t1_imu) const;

 private:
  void flagSaturation(size_t idx);
  void flagPlateaus(size_t idx);
  void setFlag(size_t idx, uint8_t flag);
  void trim();

  ImuParams p_;
  std::deque<StoredImu> buf_;
  ImuBufferStats stats_;
  int consecutive_too_old_ = 0;
};

}  // namespace twv
