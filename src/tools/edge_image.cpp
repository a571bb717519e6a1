// edge_image: runs the edge stage on one image and writes the 2D wire-candidate mask.
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "thin_wire_vo/config/config.h"
#include "thin_wire_vo/core/edges/edge_detector.h"

namespace {

const char* kUsage =
    "usage: edge_image --input IMG --output MASK.png [--config YAML] [--edges ALL.png]\n"
    "                  [--iterations N]\n"
    "\n"
    "Runs the thin_wire_vo edge stage (DoG zero crossings, linking, small-component\n"
    "filter, 2D wire-candidate label) on one image, converted to grey.\n"
    "  --input IMG        image to read (any format OpenCV reads)\n"
    "  --output MASK.png  8-bit mask: 255 at pixels of 2D wire-candidate edge points, 0 elsewhere\n"
    "  --edges ALL.png    optional 8-bit mask of all edge points kept after filtering\n"
    "  --config YAML      parameters (config/default.yaml layout; only the edges: group is used)\n"
    "  --iterations N     detect() runs on the same image, default 5: the automatic threshold\n"
    "                     controller has no history on a single image, so the image is\n"
    "                     processed N times and the last result is written\n"
    "  --help             this text\n"
    "Exit status: 0 on success, 1 on unreadable input / unwritable output / bad config,\n"
    "2 on bad arguments.\n";

int fail(int code, const std::string& msg) {
  std::fprintf(stderr, "edge_image: %s\n", msg.c_str());
  return code;
}

cv::Mat maskOf(const twv::EdgeMap& map, bool wires_only) {
  cv::Mat mask(map.height, map.width, CV_8UC1, cv::Scalar(0));
  for (const twv::EdgePoint& p : map.points) {
    if (p.filtered || (wires_only && p.label != twv::kLabelWireCandidate)) continue;
    const int x = static_cast<int>(p.pos_px.x() + 0.5f), y = static_cast<int>(p.pos_px.y() + 0.5f);
    if (x >= 0 && y >= 0 && x < map.width && y < map.height) mask.at<uint8_t>(y, x) = 255;
  }
  return mask;
}

}  // namespace

int main(int argc, char** argv) {
  // One-line errors: OpenCV's own warnings (e.g. imread of a missing file) are silenced.
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
  std::string input, output, config, edges_out;
  int iterations = 5;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    if (i + 1 >= argc) return fail(2, "missing value after " + a + " (see --help)");
    const std::string v = argv[++i];
    if (a == "--input") {
      input = v;
    } else if (a == "--output") {
      output = v;
    } else if (a == "--config") {
      config = v;
    } else if (a == "--edges") {
      edges_out = v;
    } else if (a == "--iterations") {
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (end == v.c_str() || *end != '\0' || n < 1 || n > 1000)
        return fail(2, "--iterations must be an integer in [1, 1000]");
      iterations = static_cast<int>(n);
    } else {
      return fail(2, "unknown argument " + a + " (see --help)");
    }
  }
  if (input.empty() || output.empty())
    return fail(2, "--input and --output are required (see --help)");

  twv::PipelineParams params;
  if (!config.empty()) {
    std::string err;
    if (!twv::loadParamsYaml(config, &params, &err))
      return fail(1, "config " + config + ": " + err);
  }
  if (!std::ifstream(input).good())
    return fail(1, "cannot read image '" + input + "': no such readable file");
  const cv::Mat gray = cv::imread(input, cv::IMREAD_GRAYSCALE);
  if (gray.empty()) return fail(1, "cannot read image '" + input + "': not a decodable image");

  try {
    twv::EdgeDetector detector(params.edges);
    twv::EdgeMap map;
    for (int i = 0; i < iterations; ++i) detector.detect(gray, map);
    if (!cv::imwrite(output, maskOf(map, true))) return fail(1, "cannot write '" + output + "'");
    if (!edges_out.empty() && !cv::imwrite(edges_out, maskOf(map, false)))
      return fail(1, "cannot write '" + edges_out + "'");
    const twv::EdgeStats& s = detector.stats();
    std::fprintf(stderr,
                 "edge_image: %dx%d threshold %.2f grey/px, %d points kept (%d raw), %d chains, "
                 "%d wire-candidate points in %d chains, %.2f ms\n",
                 gray.cols, gray.rows, s.threshold, s.kept_points, s.raw_points, s.chains,
                 s.wire_candidate_points, s.wire_candidate_chains, s.total_ms);
  } catch (const std::exception& e) {
    return fail(1, e.what());
  }
  return 0;
}
