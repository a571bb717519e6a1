// EuRoC/ASL folders and phone recordings (frames named by stamp + IMU CSV + camera YAML).
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

#include "dataset_internal.h"
#include "thin_wire_vo/dataset/parsers.h"

namespace twv {
namespace internal {

namespace fs = std::filesystem;

namespace {

std::string encodingOf(const cv::Mat& m) {
  switch (m.type()) {
    case CV_8UC1:
      return "mono8";
    case CV_16UC1:
      return "mono16";
    case CV_8UC3:
      return "bgr8";  // imread's order
    case CV_8UC4:
      return "bgra8";
    default:
      return "unknown";
  }
}

}  // namespace

void FolderReader::reportParse(const ParseReport& rep) {
  for (const std::string& s : rep.issues) warn(s);
  const int shown = static_cast<int>(rep.issues.size());
  const int total = rep.bad_rows + rep.non_monotonic + rep.duplicates;
  if (total > shown) warn(std::to_string(total - shown) + " more row problems not listed");
}

void FolderReader::finishSetup() {
  frames_expected_ = static_cast<int>(frames_.size());
  reported_.assign(frames_.size(), 0);
  has_imu_ = !imu_.empty();
  t_start_ = frames_.empty() ? 0.0 : frames_.front().t;
  t_end_ = frames_.empty() ? 0.0 : frames_.back().t;
  if (has_imu_) {
    t_start_ = std::min(t_start_, imu_.front().t);
    t_end_ = std::max(t_end_, imu_.back().t);
    const bool overlap = !frames_.empty() && imu_.front().t <= frames_.back().t &&
                         imu_.back().t >= frames_.front().t;
    if (!overlap)
      warn("IMU stamps [" + std::to_string(imu_.front().t) + ", " + std::to_string(imu_.back().t) +
           "] s do not overlap the frame stamps [" + std::to_string(frames_.front().t) + ", " +
           std::to_string(frames_.back().t) + "] s (different clocks?)");
  }
}

void FolderReader::seek(double t_s) {
  frame_pos_ = std::lower_bound(frames_.begin(), frames_.end(), t_s,
                                [](const Frame& f, double t) { return f.t < t; }) -
               frames_.begin();
  imu_pos_ = std::lower_bound(imu_.begin(), imu_.end(), t_s,
                              [](const ImuSample& s, double t) { return s.t < t; }) -
             imu_.begin();
  camera_sent_ = false;
}

bool FolderReader::next(DatasetEvent* ev) {
  while (true) {
    const bool more_frames = frame_pos_ < frames_.size();
    if (imu_pos_ < imu_.size() && (!more_frames || imu_[imu_pos_].t <= frames_[frame_pos_].t)) {
      ev->type = EventType::kImu;
      ev->imu = imu_[imu_pos_++];
      ev->t = ev->imu.t;
      ev->frame_id = imu_frame_id_;
      ++stats_.imu_samples;
      return true;
    }
    if (!more_frames) return false;
    const Frame& f = frames_[frame_pos_];
    if (!camera_sent_) {
      camera_sent_ = true;
      ev->type = EventType::kCameraInfo;
      ev->t = f.t;
      ev->frame_id = image_frame_id_;
      ev->has_camera = true;
      ev->camera = camera_;
      ++stats_.camera_infos;
      return true;
    }
    ++frame_pos_;
    const bool first_time = !reported_[f.index];
    std::error_code ec;
    const bool exists = fs::is_regular_file(f.path, ec);
    cv::Mat raw;
    if (exists) raw = cv::imread(f.path, cv::IMREAD_UNCHANGED);
    std::string problem, err;
    int* counter = nullptr;
    if (raw.empty()) {
      if (!exists) {
        problem = "missing frame " + f.path + " (skipped)";
        counter = &stats_.frames_missing;
      } else {
        problem = "unreadable frame " + f.path + " (skipped)";
        counter = &stats_.frames_corrupt;
      }
    } else if (raw.cols != camera_.width || raw.rows != camera_.height) {
      problem = "frame " + f.path + " is " + std::to_string(raw.cols) + "x" +
                std::to_string(raw.rows) + ", calibration says " + std::to_string(camera_.width) +
                "x" + std::to_string(camera_.height) + " (skipped)";
      counter = &stats_.frames_corrupt;
    }
    const std::string enc = raw.empty() ? "" : encodingOf(raw);
    if (!counter && !toMono8(raw, enc, &ev->gray, opts_.keep_color ? &ev->color : nullptr, &err)) {
      problem = "frame " + f.path + ": " + err + " (skipped)";
      counter = &stats_.frames_bad_encoding;
    }
    if (counter) {
      if (first_time) {
        reported_[f.index] = 1;
        ++*counter;
        warn(problem);
      }
      continue;
    }
    ev->type = EventType::kImage;
    ev->t = f.t;
    ev->frame_id = image_frame_id_;
    ev->source_encoding = enc;
    ev->frame_index = f.index;
    ev->has_camera = true;
    ev->camera = camera_;
    if (!opts_.keep_color) ev->color.release();
    ++stats_.frames_read;
    return true;
  }
}

// ---------------------------------------------------------------------------------------
class EurocReader : public FolderReader {
 public:
  InputKind kind() const override { return InputKind::kEuroc; }
  bool open(const std::string& path, const DatasetOptions& opts, std::string* error);
};

bool EurocReader::open(const std::string& path, const DatasetOptions& opts, std::string* error) {
  opts_ = opts;
  const std::string root = eurocRoot(path);
  if (root.empty()) {
    *error = path + ": not an EuRoC folder (no mav0/cam0/)";
    return false;
  }
  const fs::path cam0 = fs::path(root) / "cam0";
  std::string text, e;
  if (!readTextFile((cam0 / "sensor.yaml").string(), &text, error)) return false;
  EurocSensor cam_sensor;
  if (!parseEurocSensorYaml(text, &cam_sensor, &e)) {
    *error = (cam0 / "sensor.yaml").string() + ": " + e;
    return false;
  }
  if (!cam_sensor.has_camera) {
    *error = (cam0 / "sensor.yaml").string() + ": no camera intrinsics/resolution";
    return false;
  }
  camera_ = cam_sensor.camera;
  has_camera_ = true;
  image_frame_id_ = "cam0";
  imu_frame_id_ = "imu0";

  if (!readTextFile((cam0 / "data.csv").string(), &text, error)) return false;
  std::vector<EurocImageRow> rows;
  ParseReport rep;
  if (!parseEurocImageCsv(text, (cam0 / "data.csv").string(), &rows, &rep, error)) return false;
  reportParse(rep);
  stats_.frame_rows_bad = rep.bad_rows;
  stats_.frames_non_monotonic = rep.non_monotonic;
  stats_.frames_duplicate = rep.duplicates;
  stats_.frames_listed = static_cast<int>(rows.size());
  for (size_t i = 0; i < rows.size(); ++i)
    frames_.push_back({static_cast<double>(rawToSeconds(rows[i].stamp_ns, TimeUnit::kNs)),
                       (cam0 / "data" / rows[i].filename).string(), static_cast<int>(i)});

  const fs::path imu0 = fs::path(root) / "imu0";
  std::error_code ec;
  if (opts.read_imu) {
    if (!fs::exists(imu0 / "data.csv", ec)) {
      warn("no " + (imu0 / "data.csv").string() + ": running without IMU");
    } else {
      if (!readTextFile((imu0 / "data.csv").string(), &text, error)) return false;
      ParseReport irep;
      ImuCsvLayout layout;
      if (!parseImuCsv(text, (imu0 / "data.csv").string(), &imu_, &irep, &layout, error))
        return false;
      reportParse(irep);
      stats_.imu_rows_bad = irep.bad_rows;
      stats_.imu_non_monotonic = irep.non_monotonic;
      stats_.imu_duplicates = irep.duplicates;
    }
  }
  // Extrinsics: T_BS maps sensor points to the body; T_cam_imu = inv(T_B_cam) * T_B_imu.
  Eigen::Isometry3d T_B_imu = Eigen::Isometry3d::Identity();
  bool have_imu_T = false;
  if (fs::exists(imu0 / "sensor.yaml", ec)) {
    EurocSensor imu_sensor;
    if (!readTextFile((imu0 / "sensor.yaml").string(), &text, error)) return false;
    if (!parseEurocSensorYaml(text, &imu_sensor, &e)) {
      *error = (imu0 / "sensor.yaml").string() + ": " + e;
      return false;
    }
    if (imu_sensor.has_T_BS) {
      T_B_imu = imu_sensor.T_BS;
      have_imu_T = true;
    }
  }
  if (cam_sensor.has_T_BS) {
    if (!have_imu_T)
      warn("imu0/sensor.yaml has no T_BS: taking the IMU as the body frame (EuRoC convention)");
    T_cam_imu_ = cam_sensor.T_BS.inverse() * T_B_imu;
    has_T_cam_imu_ = true;
  }
  description_ = "EuRoC folder " + root + " (cam0" + (imu_.empty() ? "" : " + imu0") + ")";
  finishSetup();
  return true;
}

// ---------------------------------------------------------------------------------------
bool findPhoneLayout(const std::string& path, PhoneLayout* L, std::string* error) {
  std::error_code ec;
  std::vector<std::string> csvs, yamls, top_images;
  std::vector<std::string> image_dirs;
  for (const auto& de : fs::directory_iterator(path, ec)) {
    const fs::path& p = de.path();
    if (de.is_regular_file(ec)) {
      if (isImageFile(p))
        top_images.push_back(p.filename().string());
      else if (hasExtension(p, {".csv"}))
        csvs.push_back(p.string());
      else if (hasExtension(p, {".yaml", ".yml"}))
        yamls.push_back(p.string());
    } else if (de.is_directory(ec)) {
      for (const auto& d2 : fs::directory_iterator(p, ec))
        if (d2.is_regular_file(ec) && isImageFile(d2.path())) {
          image_dirs.push_back(p.string());
          break;
        }
    }
  }
  if (ec) {
    *error = "cannot list " + path;
    return false;
  }
  auto pick = [](std::vector<std::string> v, std::initializer_list<const char*> prefer) {
    if (v.size() == 1) return v[0];
    std::sort(v.begin(), v.end());
    for (const char* w : prefer)
      for (const auto& s : v) {
        std::string n = fs::path(s).filename().string();
        for (char& c : n) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        if (n.find(w) != std::string::npos) return s;
      }
    return std::string();
  };
  L->images.clear();
  if (!top_images.empty()) {
    L->images_dir = path;
    L->images = top_images;
  } else if (image_dirs.size() == 1) {
    L->images_dir = image_dirs[0];
    for (const auto& de : fs::directory_iterator(image_dirs[0], ec))
      if (de.is_regular_file(ec) && isImageFile(de.path()))
        L->images.push_back(de.path().filename().string());
  } else if (image_dirs.size() > 1) {
    const std::string d = pick(image_dirs, {"frame", "image", "cam"});
    if (d.empty()) {
      *error = "image files in " + std::to_string(image_dirs.size()) + " subfolders, expected one";
      return false;
    }
    L->images_dir = d;
    for (const auto& de : fs::directory_iterator(d, ec))
      if (de.is_regular_file(ec) && isImageFile(de.path()))
        L->images.push_back(de.path().filename().string());
  }
  std::sort(L->images.begin(), L->images.end());
  std::string missing;
  auto need = [&missing](const std::string& what) {
    missing += (missing.empty() ? " " : ", ") + what;
  };
  if (L->images.empty()) need("image files (.png/.jpg)");
  L->imu_csv = csvs.empty() ? "" : pick(csvs, {"imu", "sensor", "inertial"});
  if (L->imu_csv.empty())
    need(csvs.empty() ? "an IMU *.csv" : "a single IMU *.csv (several found; name one imu*.csv)");
  L->camera_yaml = yamls.empty() ? "" : pick(yamls, {"cam", "calib", "intrinsic"});
  if (L->camera_yaml.empty())
    need(yamls.empty() ? "a camera *.yaml" : "a single camera *.yaml (several found)");
  if (!missing.empty()) {
    *error = "missing" + missing;
    return false;
  }
  return true;
}

class PhoneReader : public FolderReader {
 public:
  InputKind kind() const override { return InputKind::kPhone; }
  bool open(const std::string& path, const DatasetOptions& opts, std::string* error);
};

bool PhoneReader::open(const std::string& path, const DatasetOptions& opts, std::string* error) {
  opts_ = opts;
  PhoneLayout L;
  std::string e;
  if (!findPhoneLayout(path, &L, &e)) {
    *error = path + ": not a phone recording: " + e;
    return false;
  }
  std::string text;
  if (!readTextFile(L.camera_yaml, &text, error)) return false;
  CameraYaml cy;
  if (!parseCameraCalibrationYaml(text, &cy, &e)) {
    *error = L.camera_yaml + ": " + e;
    return false;
  }
  camera_ = cy.camera;
  has_camera_ = true;
  has_T_cam_imu_ = cy.has_T_cam_imu;
  T_cam_imu_ = cy.T_cam_imu;
  image_frame_id_ = "camera";
  imu_frame_id_ = "imu";

  // Frame stamps from file names; the unit is decided once for all frames.
  std::vector<long double> raw;
  std::vector<std::string> names;
  bool any_frac = false;
  for (const std::string& n : L.images) {
    long double v;
    bool frac;
    if (!parseStampFromStem(fs::path(n).stem().string(), &v, &frac)) {
      ++stats_.frame_rows_bad;
      warn("frame file name '" + n + "' is not a timestamp (skipped)");
      continue;
    }
    any_frac = any_frac || frac;
    raw.push_back(v);
    names.push_back(n);
  }
  if (names.empty()) {
    *error = L.images_dir + ": no frame named by a timestamp (e.g. 1583412345123456789.png)";
    return false;
  }
  std::vector<size_t> order(names.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return raw[a] < raw[b]; });
  std::vector<long double> sorted;
  for (size_t i : order) sorted.push_back(raw[i]);
  const TimeUnit unit = resolveTimeUnit(sorted, any_frac, 1e-3, 5.0);
  stats_.frames_listed = static_cast<int>(names.size());
  for (size_t k = 0; k < order.size(); ++k) {
    const double t = static_cast<double>(rawToSeconds(raw[order[k]], unit));
    if (!frames_.empty() && frames_.back().t == t) {
      ++stats_.frames_duplicate;
      warn("frames " + fs::path(frames_.back().path).filename().string() + " and " +
           names[order[k]] + " have the same stamp (second skipped)");
      continue;
    }
    frames_.push_back(
        {t, (fs::path(L.images_dir) / names[order[k]]).string(), static_cast<int>(frames_.size())});
  }

  // Image size vs calibration: a uniformly resized recording rescales the intrinsics.
  for (const Frame& f : frames_) {
    cv::Mat probe = cv::imread(f.path, cv::IMREAD_UNCHANGED);
    if (probe.empty()) continue;
    if (probe.cols != camera_.width || probe.rows != camera_.height) {
      const double sx = double(probe.cols) / camera_.width,
                   sy = double(probe.rows) / camera_.height;
      if (std::fabs(sx / sy - 1.0) > 0.01) {
        *error = "frames are " + std::to_string(probe.cols) + "x" + std::to_string(probe.rows) +
                 " but " + L.camera_yaml + " is for " + std::to_string(camera_.width) + "x" +
                 std::to_string(camera_.height) + " (different aspect ratio)";
        return false;
      }
      warn("frames are " + std::to_string(probe.cols) + "x" + std::to_string(probe.rows) +
           ", calibration is " + std::to_string(camera_.width) + "x" +
           std::to_string(camera_.height) + ": intrinsics scaled");
      camera_ = camera_.scaled(sx, sy);
      camera_.width = probe.cols;
      camera_.height = probe.rows;
    }
    break;
  }

  if (opts.read_imu) {
    if (!readTextFile(L.imu_csv, &text, error)) return false;
    ParseReport rep;
    ImuCsvLayout layout;
    if (!parseImuCsv(text, L.imu_csv, &imu_, &rep, &layout, error)) return false;
    reportParse(rep);
    stats_.imu_rows_bad = rep.bad_rows;
    stats_.imu_non_monotonic = rep.non_monotonic;
    stats_.imu_duplicates = rep.duplicates;
  }
  description_ = "phone recording " + L.images_dir + " (" + std::to_string(frames_.size()) +
                 " frames, stamps in " + timeUnitName(unit) + ") + " +
                 fs::path(L.imu_csv).filename().string() + " + " +
                 fs::path(L.camera_yaml).filename().string();
  finishSetup();
  return true;
}

}  // namespace internal

std::unique_ptr<DatasetReader> openEuroc(const std::string& path, const DatasetOptions& opts,
                                         std::string* error) {
  auto r = std::make_unique<internal::EurocReader>();
  if (!r->open(path, opts, error)) return nullptr;
  return r;
}

std::unique_ptr<DatasetReader> openPhone(const std::string& path, const DatasetOptions& opts,
                                         std::string* error) {
  auto r = std::make_unique<internal::PhoneReader>();
  if (!r->open(path, opts, error)) return nullptr;
  return r;
}

}  // namespace twv
