// Temp folders and small file helpers for the dataset tests.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "thin_wire_vo/dataset/dataset.h"

namespace twv_test {

namespace fs = std::filesystem;

class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "twv_dataset_test_XXXXXX").string();
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    path_ = mkdtemp(buf.data());
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& rel) const { return (fs::path(path_) / rel).string(); }

 private:
  std::string path_;
};

inline void writeFile(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream f(path, std::ios::binary);
  f << text;
}

// A textured test image whose mean differs per frame (so frames can be told apart).
inline cv::Mat testImage(int w, int h, int k) {
  cv::Mat m(h, w, CV_8UC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      m.at<uint8_t>(y, x) = static_cast<uint8_t>((x * 7 + y * 3 + k * 20) & 0xff);
  return m;
}

// Reads all events; warnings are collected.
struct Collected {
  std::vector<twv::DatasetEvent> events;
  int images = 0, imu = 0, infos = 0;
};
inline Collected readAll(twv::DatasetReader* r) {
  Collected c;
  twv::DatasetEvent ev;
  while (r->next(&ev)) {
    c.events.push_back(ev);
    if (ev.type == twv::EventType::kImage) ++c.images;
    if (ev.type == twv::EventType::kImu) ++c.imu;
    if (ev.type == twv::EventType::kCameraInfo) ++c.infos;
  }
  return c;
}

inline std::string sharedData(const std::string& rel) {
  if (const char* env = std::getenv("TWV_SHARED_DATA")) return (fs::path(env) / rel).string();
  return (fs::path(TWV_SOURCE_DIR) / ".." / "shared" / "data" / rel).string();
}

}  // namespace twv_test
