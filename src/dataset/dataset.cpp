// Input-kind detection, image conversion and the reader factory.
#include "thin_wire_vo/dataset/dataset.h"

#include <filesystem>
#include <iostream>
#include <opencv2/imgproc.hpp>

#include "dataset_internal.h"

namespace twv {

namespace fs = std::filesystem;

const char* inputKindName(InputKind k) {
  switch (k) {
    case InputKind::kRosbag:
      return "rosbag";
    case InputKind::kEuroc:
      return "euroc";
    case InputKind::kPhone:
      return "phone";
    default:
      return "unknown";
  }
}

void DatasetReader::warn(const std::string& msg) {
  ++stats_.warnings;
  if (stats_.warnings > opts_.max_warnings) return;
  std::string m = msg;
  if (stats_.warnings == opts_.max_warnings) m += " (further warnings are only counted)";
  if (opts_.warn)
    opts_.warn(m);
  else
    std::cerr << "[dataset] warning: " << m << "\n";
}

namespace internal {

bool isImageFile(const fs::path& p) {
  std::string ext = p.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".pgm" || ext == ".bmp";
}

bool hasExtension(const fs::path& p, std::initializer_list<const char*> exts) {
  std::string ext = p.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const char* e : exts)
    if (ext == e) return true;
  return false;
}

bool readTextFile(const std::string& path, std::string* text, std::string* error) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    *error = path + ": no such file";
    return false;
  }
  const auto size = fs::file_size(path, ec);
  if (ec || size > (size_t(1) << 31)) {
    *error = path + ": cannot read (size)";
    return false;
  }
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) {
    *error = path + ": cannot open";
    return false;
  }
  text->resize(size);
  const size_t n = size ? std::fread(&(*text)[0], 1, size, f) : 0;
  std::fclose(f);
  if (n != size) {
    *error = path + ": read error";
    return false;
  }
  return true;
}

std::string eurocRoot(const std::string& path) {
  std::error_code ec;
  const fs::path p(path);
  if (fs::is_directory(p / "mav0" / "cam0", ec)) return (p / "mav0").string();
  if (fs::is_directory(p / "cam0", ec) && fs::exists(p / "cam0" / "data.csv", ec))
    return p.string();
  return "";
}

}  // namespace internal

InputKind detectInputKind(const std::string& path, std::string* error) {
  std::error_code ec;
  const fs::path p(path);
  if (path.empty()) {
    *error = "no input path given";
    return InputKind::kUnknown;
  }
  if (!fs::exists(p, ec)) {
    *error = path + ": no such file or directory";
    return InputKind::kUnknown;
  }
  if (fs::is_regular_file(p, ec)) {
    if (internal::hasExtension(p, {".bag"})) return InputKind::kRosbag;
    *error = path + ": a file that is not a .bag (expected a rosbag or a dataset folder)";
    return InputKind::kUnknown;
  }
  if (!fs::is_directory(p, ec)) {
    *error = path + ": neither a file nor a folder";
    return InputKind::kUnknown;
  }
  if (!internal::eurocRoot(path).empty()) return InputKind::kEuroc;
  if (fs::exists(p / "mav0", ec)) {
    *error = path + ": has mav0/ but no mav0/cam0/ (EuRoC layout incomplete)";
    return InputKind::kUnknown;
  }
  internal::PhoneLayout layout;
  std::string e;
  if (internal::findPhoneLayout(path, &layout, &e)) return InputKind::kPhone;
  *error = path + ": not a dataset folder (no mav0/; as a phone recording: " + e + ")";
  return InputKind::kUnknown;
}

bool toMono8(const cv::Mat& src, const std::string& encoding, cv::Mat* gray, cv::Mat* color,
             std::string* error) {
  if (src.empty()) {
    *error = "empty image";
    return false;
  }
  const bool rgb_order = encoding.rfind("rgb", 0) == 0;
  // Always fresh buffers: a consumer may still hold the previous frame's Mat.
  gray->release();
  if (color) color->release();
  switch (src.type()) {
    case CV_8UC1:
      *gray = src.clone();
      return true;
    case CV_16UC1:
      // mono16 keeps the full range in 16 bits: the high byte is the mono8 value.
      src.convertTo(*gray, CV_8U, 1.0 / 256.0);
      return true;
    case CV_8UC3:
      cv::cvtColor(src, *gray, rgb_order ? cv::COLOR_RGB2GRAY : cv::COLOR_BGR2GRAY);
      if (color) {
        if (rgb_order)
          cv::cvtColor(src, *color, cv::COLOR_RGB2BGR);
        else
          *color = src.clone();
      }
      return true;
    case CV_8UC4:
      cv::cvtColor(src, *gray, rgb_order ? cv::COLOR_RGBA2GRAY : cv::COLOR_BGRA2GRAY);
      if (color) cv::cvtColor(src, *color, rgb_order ? cv::COLOR_RGBA2BGR : cv::COLOR_BGRA2BGR);
      return true;
    default:
      *error = "unsupported pixel type (" + std::to_string(src.channels()) + " channels, depth " +
               std::to_string(src.depth()) + ")";
      return false;
  }
}

std::unique_ptr<DatasetReader> openDataset(const std::string& path, const DatasetOptions& opts,
                                           std::string* error) {
  switch (detectInputKind(path, error)) {
    case InputKind::kRosbag:
      return openRosbag(path, opts, error);
    case InputKind::kEuroc:
      return openEuroc(path, opts, error);
    case InputKind::kPhone:
      return openPhone(path, opts, error);
    default:
      return nullptr;
  }
}

}  // namespace twv
