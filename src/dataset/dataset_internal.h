// Helpers shared by the readers (not part of the public API).
#pragma once

#include <filesystem>
#include <initializer_list>
#include <string>
#include <vector>

#include "thin_wire_vo/dataset/dataset.h"
#include "thin_wire_vo/dataset/parsers.h"

namespace twv {
namespace internal {

bool isImageFile(const std::filesystem::path& p);
bool hasExtension(const std::filesystem::path& p, std::initializer_list<const char*> exts);
bool readTextFile(const std::string& path, std::string* text, std::string* error);
// The mav0 folder of an EuRoC dataset at path (path itself or path/mav0), or "".
std::string eurocRoot(const std::string& path);

struct PhoneLayout {
  std::string images_dir;
  std::vector<std::string> images;  // sorted file names
  std::string imu_csv;              // empty if none
  std::string camera_yaml;
};
// Images directly in path or in exactly one subfolder; one *.csv (preferring a name with
// "imu"); one *.yaml/*.yml (preferring "cam"/"calib"). false + what is missing.
bool findPhoneLayout(const std::string& path, PhoneLayout* layout, std::string* error);

// A folder dataset: frames listed with stamps, IMU samples in memory, merged by stamp.
class FolderReader : public DatasetReader {
 public:
  bool next(DatasetEvent* ev) override;
  void seek(double t_s) override;

 protected:
  struct Frame {
    double t;
    std::string path;
    int index;
  };
  // Fills timing fields from frames_ / imu_ once they are set.
  void finishSetup();
  // Passes a parser's line-numbered issues on as warnings.
  void reportParse(const ParseReport& rep);
  std::vector<Frame> frames_;
  std::vector<ImuSample> imu_;
  std::vector<char> reported_;  // per frame: its problem was already counted
  size_t frame_pos_ = 0, imu_pos_ = 0;
  bool camera_sent_ = false;
};

}  // namespace internal
}  // namespace twv
