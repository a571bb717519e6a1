// alert_cues: turns thin_wire_vo/WireAlertArray messages into audio cues a blind user can
// follow.
//
//   * a short tone burst ("beep") repeated while a wire is ahead; the repetition rate rises
//     as time_to_contact falls (interval = clamp(base + slope * ttc));
//   * panned left/right by bearing (constant-power; positive bearing = user's left);
//   * head-height wires beep an octave higher than torso-height ones;
//   * silence while the alerts array is empty (and after ~stale_s without any message).
//
// The most urgent alert (smallest time_to_contact, then smallest distance) drives the cue.
//
// Output: the default ALSA device (libasound is loaded at run time; without a device the
// node warns once and keeps running), or, with ~wav_out:=FILE, a 16-bit stereo WAV file
// synthesised in alert *message* time (header stamps): continuous, silence between alerts,
// its header rewritten every ~wav_flush_s of audio and on shutdown, so that even a killed
// node leaves a valid file.
#include <dlfcn.h>
#include <ros/ros.h>
#include <thin_wire_vo/WireAlertArray.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#if __has_include(<alsa/asoundlib.h>)
#include <alsa/asoundlib.h>

#include "ros_tool_args.h"
#define TWV_HAVE_ALSA_HEADERS 1
#else
#define TWV_HAVE_ALSA_HEADERS 0
#endif

namespace {

constexpr double kPi = 3.14159265358979323846;

void printHelp() {
  std::printf(
      "usage: alert_cues [ROS remappings and _params]\n"
      "Audio cues for thin_wire_vo alerts (subscribes thin_wire_vo/WireAlertArray on "
      "'alerts').\n"
      "  rosrun thin_wire_vo alert_cues alerts:=/thin_wire_vo/alerts\n"
      "  rosrun thin_wire_vo alert_cues alerts:=/thin_wire_vo/alerts _wav_out:=/tmp/cues.wav\n"
      "Parameters (private):\n"
      "  ~wav_out        WAV file to write instead of playing (message time); '' = audio device\n"
      "  ~device         ALSA device name (default 'default')\n"
      "  ~sample_rate    Hz (default 22050)\n"
      "  ~volume         0..1 peak amplitude (default 0.5)\n"
      "  ~torso_hz       tone of torso-height wires (default 660)\n"
      "  ~head_hz        tone of head-height wires (default 1320)\n"
      "  ~interval_base_s, ~interval_per_ttc_s  beep interval = base + per_ttc * ttc\n"
      "                  (defaults 0.10, 0.15), clamped to [~interval_min_s, ~interval_max_s]\n"
      "                  (defaults 0.12, 1.20); not approaching (ttc = inf): ~interval_max_s\n"
      "  ~beep_s         longest beep (default 0.12 s; at most 45%% of the interval)\n"
      "  ~full_pan_rad   bearing panned fully to one side (default 0.6 rad)\n"
      "  ~stale_s        silence when no alert message came for this long (default 0.5 s)\n"
      "  ~max_gap_s      longest silence written for a gap between messages (default 5 s)\n"
      "  ~wav_flush_s    WAV header rewritten every this many seconds of audio (default 1)\n");
}

// ---------------------------------------------------------------------------------------
// What is to be heard, and the synthesiser that turns it into samples.
// ---------------------------------------------------------------------------------------
struct Cue {
  bool active = false;
  bool head = false;
  float bearing = 0.f;  // rad, + = left
  float ttc = std::numeric_limits<float>::infinity();
};

struct SynthParams {
  int sample_rate = 22050;
  double volume = 0.5;
  double torso_hz = 660.0;
  double head_hz = 1320.0;
  double interval_base_s = 0.10;
  double interval_per_ttc_s = 0.15;
  double interval_min_s = 0.12;
  double interval_max_s = 1.20;
  double beep_s = 0.12;
  double full_pan_rad = 0.6;
};

class Synth {
 public:
  explicit Synth(const SynthParams& p) : p_(p) {}

  double intervalFor(const Cue& c) const {
    if (!std::isfinite(c.ttc) || c.ttc < 0.f) return p_.interval_max_s;
    return std::clamp(p_.interval_base_s + p_.interval_per_ttc_s * c.ttc, p_.interval_min_s,
                      p_.interval_max_s);
  }

  // Appends n interleaved stereo frames (L, R) for the cue to out.
  void render(const Cue& c, size_t n, std::vector<int16_t>& out) {
    out.reserve(out.size() + 2 * n);
    if (!c.active) {
      // Let a beep in progress finish (no click), then silence; the next alert beeps at once.
      size_t i = 0;
      for (; i < n && since_beep_s_ >= 0.0 && since_beep_s_ < last_.beep; ++i) sample(last_, out);
      since_beep_s_ = -1.0;
      out.insert(out.end(), 2 * (n - i), 0);
      return;
    }
    Tone t;
    t.interval = intervalFor(c);
    t.beep = std::min(p_.beep_s, 0.45 * t.interval);
    t.ramp = std::min(0.005, 0.25 * t.beep);
    t.hz = c.head ? p_.head_hz : p_.torso_hz;
    t.head = c.head;
    const double pan = std::clamp(static_cast<double>(c.bearing) / p_.full_pan_rad, -1.0, 1.0);
    const double theta = (1.0 - pan) * kPi / 4.0;  // pan +1 (left) -> theta 0 -> all left
    t.gl = std::cos(theta);
    t.gr = std::sin(theta);
    last_ = t;
    for (size_t i = 0; i < n; ++i) {
      if (since_beep_s_ < 0.0 || since_beep_s_ >= t.interval) since_beep_s_ = 0.0;
      sample(t, out);
    }
  }

  int sampleRate() const { return p_.sample_rate; }

 private:
  struct Tone {
    double interval = 1.0, beep = 0.0, ramp = 0.005, hz = 660.0, gl = 0.0, gr = 0.0;
    bool head = false;
  };

  void sample(const Tone& t, std::vector<int16_t>& out) {
    const double dt = 1.0 / p_.sample_rate;
    const double beep = t.beep, ramp = t.ramp, hz = t.hz, gl = t.gl, gr = t.gr;
    double env = 0.0;
    if (since_beep_s_ < beep) {
      const double a = std::min(since_beep_s_, beep - since_beep_s_);
      env = a >= ramp ? 1.0 : 0.5 - 0.5 * std::cos(kPi * a / ramp);
    }
    double s = 0.0;
    if (env > 0.0) {
      s = p_.volume * env * std::sin(phase_);
      // a little second harmonic for head cues makes them brighter, not only higher
      if (t.head) s = p_.volume * env * (0.8 * std::sin(phase_) + 0.2 * std::sin(2 * phase_));
    }
    phase_ += 2.0 * kPi * hz * dt;
    if (phase_ > 2.0 * kPi) phase_ -= 2.0 * kPi;
    since_beep_s_ += dt;
    out.push_back(static_cast<int16_t>(std::lround(32767.0 * std::clamp(s * gl, -1.0, 1.0))));
    out.push_back(static_cast<int16_t>(std::lround(32767.0 * std::clamp(s * gr, -1.0, 1.0))));
  }

  SynthParams p_;
  Tone last_;
  double phase_ = 0.0;
  double since_beep_s_ = -1.0;
};

Cue cueFrom(const thin_wire_vo::WireAlertArray& msg) {
  Cue best;
  float best_dist = std::numeric_limits<float>::infinity();
  for (const auto& a : msg.alerts) {
    const float ttc = std::isfinite(a.time_to_contact) && a.time_to_contact >= 0.f
                          ? a.time_to_contact
                          : std::numeric_limits<float>::infinity();
    const float dist =
        std::isfinite(a.distance) ? a.distance : std::numeric_limits<float>::infinity();
    const bool head = a.level == thin_wire_vo::WireAlert::LEVEL_HEAD;
    bool better = !best.active || ttc < best.ttc;
    if (best.active && ttc == best.ttc)
      better = dist < best_dist || (dist == best_dist && head && !best.head);
    if (better) {
      best.active = true;
      best.head = head;
      best.bearing = std::isfinite(a.bearing) ? a.bearing : 0.f;
      best.ttc = ttc;
      best_dist = dist;
    }
  }
  return best;
}

// ---------------------------------------------------------------------------------------
// WAV writer: 16-bit PCM stereo; the header is rewritten by finalise(), which is cheap.
// ---------------------------------------------------------------------------------------
class WavWriter {
 public:
  bool open(const std::string& path, int rate) {
    f_ = std::fopen(path.c_str(), "wb");
    if (!f_) return false;
    rate_ = rate;
    frames_ = 0;
    writeHeader();
    return std::ferror(f_) == 0;
  }
  void write(const std::vector<int16_t>& lr) {
    if (!f_ || lr.empty()) return;
    // WAV is little-endian; so is every machine this runs on (x86-64, arm64).
    std::fwrite(lr.data(), sizeof(int16_t), lr.size(), f_);
    frames_ += lr.size() / 2;
  }
  void finalise() {
    if (!f_) return;
    std::fflush(f_);
    const long end = std::ftell(f_);
    std::fseek(f_, 0, SEEK_SET);
    writeHeader();
    std::fseek(f_, end, SEEK_SET);
    std::fflush(f_);
  }
  void close() {
    if (!f_) return;
    finalise();
    std::fclose(f_);
    f_ = nullptr;
  }
  uint64_t frames() const { return frames_; }

 private:
  void put32(uint32_t v) {
    unsigned char b[4] = {static_cast<unsigned char>(v), static_cast<unsigned char>(v >> 8),
                          static_cast<unsigned char>(v >> 16), static_cast<unsigned char>(v >> 24)};
    std::fwrite(b, 1, 4, f_);
  }
  void put16(uint16_t v) {
    unsigned char b[2] = {static_cast<unsigned char>(v), static_cast<unsigned char>(v >> 8)};
    std::fwrite(b, 1, 2, f_);
  }
  void writeHeader() {
    const uint64_t data = std::min<uint64_t>(frames_ * 4, 0xFFFFFFFFull - 36);
    std::fwrite("RIFF", 1, 4, f_);
    put32(static_cast<uint32_t>(36 + data));
    std::fwrite("WAVEfmt ", 1, 8, f_);
    put32(16);
    put16(1);  // PCM
    put16(2);  // channels
    put32(static_cast<uint32_t>(rate_));
    put32(static_cast<uint32_t>(rate_ * 4));
    put16(4);   // block align
    put16(16);  // bits
    std::fwrite("data", 1, 4, f_);
    put32(static_cast<uint32_t>(data));
  }
  std::FILE* f_ = nullptr;
  int rate_ = 22050;
  uint64_t frames_ = 0;
};

// ---------------------------------------------------------------------------------------
// ALSA playback, libasound loaded with dlopen so that the tool builds and runs without it.
// ---------------------------------------------------------------------------------------
#if TWV_HAVE_ALSA_HEADERS
void quietAlsa(const char*, int, const char*, int, const char*, ...) {}
#endif

class AlsaOut {
 public:
  ~AlsaOut() { close(); }

  // Returns "" on success, else the reason.
  std::string open(const std::string& device, int rate) {
#if TWV_HAVE_ALSA_HEADERS
    lib_ = dlopen("libasound.so.2", RTLD_NOW | RTLD_LOCAL);
    if (!lib_) return "libasound.so.2 not found (apt-get install libasound2)";
    if (!sym(open_, "snd_pcm_open") || !sym(set_params_, "snd_pcm_set_params") ||
        !sym(writei_, "snd_pcm_writei") || !sym(recover_, "snd_pcm_recover") ||
        !sym(close_, "snd_pcm_close") || !sym(strerror_, "snd_strerror"))
      return "libasound.so.2 lacks the PCM API";
    // ALSA prints its own multi-line errors (e.g. "cannot find card '0'"); our warning says it.
    decltype(&snd_lib_error_set_handler) set_handler = nullptr;
    if (sym(set_handler, "snd_lib_error_set_handler")) set_handler(&quietAlsa);
    int err = open_(&pcm_, device.c_str(), SND_PCM_STREAM_PLAYBACK, 0);
    if (err < 0) {
      pcm_ = nullptr;
      return "cannot open ALSA device '" + device + "': " + strerror_(err);
    }
    err = set_params_(pcm_, SND_PCM_FORMAT_S16_LE, SND_PCM_ACCESS_RW_INTERLEAVED, 2, rate, 1,
                      100000 /* us latency */);
    if (err < 0) {
      std::string why = std::string("cannot configure ALSA device: ") + strerror_(err);
      close();
      return why;
    }
    return "";
#else
    (void)device;
    (void)rate;
    return "built without ALSA headers (apt-get install libasound2-dev and rebuild)";
#endif
  }

  bool write(const std::vector<int16_t>& lr) {
#if TWV_HAVE_ALSA_HEADERS
    if (!pcm_) return false;
    const int16_t* p = lr.data();
    snd_pcm_uframes_t left = lr.size() / 2;
    while (left > 0) {
      snd_pcm_sframes_t n = writei_(pcm_, p, left);
      if (n < 0) {
        if (recover_(pcm_, static_cast<int>(n), 1) < 0) return false;
        continue;
      }
      p += 2 * n;
      left -= static_cast<snd_pcm_uframes_t>(n);
    }
    return true;
#else
    (void)lr;
    return false;
#endif
  }

  void close() {
#if TWV_HAVE_ALSA_HEADERS
    if (pcm_ && close_) close_(pcm_);
    pcm_ = nullptr;
#endif
    if (lib_) dlclose(lib_);
    lib_ = nullptr;
  }

 private:
  void* lib_ = nullptr;
#if TWV_HAVE_ALSA_HEADERS
  template <typename F>
  bool sym(F& f, const char* name) {
    f = reinterpret_cast<F>(dlsym(lib_, name));
    return f != nullptr;
  }
  snd_pcm_t* pcm_ = nullptr;
  decltype(&snd_pcm_open) open_ = nullptr;
  decltype(&snd_pcm_set_params) set_params_ = nullptr;
  decltype(&snd_pcm_writei) writei_ = nullptr;
  decltype(&snd_pcm_recover) recover_ = nullptr;
  decltype(&snd_pcm_close) close_ = nullptr;
  decltype(&snd_strerror) strerror_ = nullptr;
#endif
};

// ---------------------------------------------------------------------------------------
// The node.
// ---------------------------------------------------------------------------------------
std::string describe(const Cue& c, double interval) {
  if (!c.active) return "silence";
  char buf[160];
  std::snprintf(buf, sizeof(buf), "%s wire, %s %.2f rad, ttc %s -> %.1f beeps/s",
                c.head ? "HEAD" : "torso", c.bearing >= 0.f ? "left" : "right",
                std::fabs(c.bearing), std::isfinite(c.ttc) ? std::to_string(c.ttc).c_str() : "inf",
                1.0 / interval);
  return buf;
}

class AlertCues {
 public:
  AlertCues(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
    SynthParams sp;
    pnh.param("sample_rate", sp.sample_rate, sp.sample_rate);
    pnh.param("volume", sp.volume, sp.volume);
    pnh.param("torso_hz", sp.torso_hz, sp.torso_hz);
    pnh.param("head_hz", sp.head_hz, sp.head_hz);
    pnh.param("interval_base_s", sp.interval_base_s, sp.interval_base_s);
    pnh.param("interval_per_ttc_s", sp.interval_per_ttc_s, sp.interval_per_ttc_s);
    pnh.param("interval_min_s", sp.interval_min_s, sp.interval_min_s);
    pnh.param("interval_max_s", sp.interval_max_s, sp.interval_max_s);
    pnh.param("beep_s", sp.beep_s, sp.beep_s);
    pnh.param("full_pan_rad", sp.full_pan_rad, sp.full_pan_rad);
    pnh.param("stale_s", stale_s_, stale_s_);
    pnh.param("max_gap_s", max_gap_s_, max_gap_s_);
    pnh.param("wav_flush_s", wav_flush_s_, wav_flush_s_);
    pnh.param<std::string>("wav_out", wav_path_, "");
    pnh.param<std::string>("device", device_, "default");
    if (sp.sample_rate < 8000 || sp.sample_rate > 96000) {
      ROS_WARN("alert_cues: ~sample_rate %d out of [8000, 96000]; using 22050", sp.sample_rate);
      sp.sample_rate = 22050;
    }
    sp.volume = std::clamp(sp.volume, 0.0, 1.0);
    sp.full_pan_rad = std::max(sp.full_pan_rad, 1e-3);
    sp.interval_min_s = std::max(sp.interval_min_s, 0.02);
    sp.interval_max_s = std::max(sp.interval_max_s, sp.interval_min_s);
    synth_ = std::make_unique<Synth>(sp);

    if (!wav_path_.empty()) {
      if (!wav_.open(wav_path_, sp.sample_rate))
        throw std::runtime_error("cannot write ~wav_out '" + wav_path_ +
                                 "': " + std::strerror(errno));
      ROS_INFO("alert_cues: writing cues to %s (%d Hz stereo, in alert message time)",
               wav_path_.c_str(), sp.sample_rate);
    } else {
      const std::string why = alsa_.open(device_, sp.sample_rate);
      if (why.empty()) {
        ROS_INFO("alert_cues: playing cues on ALSA device '%s'", device_.c_str());
        player_ = std::thread([this] { playLoop(); });
      } else {
        ROS_WARN(
            "alert_cues: no audio output (%s); running silently (use ~wav_out:=FILE to "
            "write a WAV file instead)",
            why.c_str());
      }
    }
    sub_ = nh.subscribe("alerts", 100, &AlertCues::onAlerts, this);
  }

  ~AlertCues() {
    running_ = false;
    if (player_.joinable()) player_.join();
    alsa_.close();
    if (!wav_path_.empty()) {
      wav_.close();
      // (rosconsole is shut down with ROS by now)
      std::printf("alert_cues: %s finalised, %.2f s of audio\n", wav_path_.c_str(),
                  static_cast<double>(wav_.frames()) / synth_->sampleRate());
      std::fflush(stdout);
    }
  }

 private:
  void onAlerts(const thin_wire_vo::WireAlertArray::ConstPtr& msg) {
    const Cue cue = cueFrom(*msg);
    ros::Time stamp = msg->header.stamp.isZero() ? ros::Time::now() : msg->header.stamp;
    std::lock_guard<std::mutex> lock(mu_);
    if (!wav_path_.empty()) advanceWav(stamp);
    cue_ = cue;
    last_msg_wall_ = ros::WallTime::now();
    logChange(cue);
  }

  // Writes audio from the previous message's stamp up to this one, with the previous cue
  // (silence after stale_s of it), then makes `stamp` the new position of the file.
  void advanceWav(const ros::Time& stamp) {
    const int rate = synth_->sampleRate();
    if (!have_pos_) {
      have_pos_ = true;
      pos_stamp_ = stamp;
      return;
    }
    double gap = (stamp - pos_stamp_).toSec();
    if (gap < 0.0) {
      if (gap < -1.0)
        ROS_WARN("alert_cues: alert stamps jumped back by %.2f s; continuing the file", -gap);
      pos_stamp_ = stamp;
      return;
    }
    if (gap > max_gap_s_) {
      ROS_WARN_THROTTLE(10.0, "alert_cues: %.1f s without alerts; writing %.1f s of silence", gap,
                        max_gap_s_);
      gap = max_gap_s_;
    }
    // Sample-accurate: the file position is pos_stamp_ + frac_ (fraction of a sample).
    const double want = gap * rate + frac_;
    const auto n = static_cast<size_t>(std::floor(want));
    frac_ = want - static_cast<double>(n);
    const auto n_active = std::min(n, static_cast<size_t>(std::max(0.0, stale_s_ * rate)));
    buf_.clear();
    synth_->render(cue_, n_active, buf_);
    if (n > n_active) synth_->render(Cue{}, n - n_active, buf_);
    wav_.write(buf_);
    pos_stamp_ = stamp;
    since_flush_ += n;
    if (since_flush_ >= wav_flush_s_ * rate) {
      wav_.finalise();
      since_flush_ = 0;
    }
  }

  void playLoop() {
    const int rate = synth_->sampleRate();
    const size_t chunk = static_cast<size_t>(rate / 50);  // 20 ms
    std::vector<int16_t> buf;
    while (running_) {
      Cue c;
      {
        std::lock_guard<std::mutex> lock(mu_);
        const bool fresh =
            !last_msg_wall_.isZero() && (ros::WallTime::now() - last_msg_wall_).toSec() < stale_s_;
        if (fresh) c = cue_;
      }
      buf.clear();
      synth_->render(c, chunk, buf);  // only this thread touches the synth in device mode
      if (!alsa_.write(buf)) {
        ROS_WARN("alert_cues: audio device write failed; running silently");
        return;
      }
    }
  }

  void logChange(const Cue& c) {
    const bool changed = c.active != logged_.active || c.head != logged_.head ||
                         (c.active && (std::fabs(c.ttc - logged_.ttc) > 0.5f ||
                                       std::fabs(c.bearing - logged_.bearing) > 0.15f));
    if (!changed) return;
    logged_ = c;
    ROS_INFO("alert_cues: %s", describe(c, synth_->intervalFor(c)).c_str());
  }

  ros::Subscriber sub_;
  std::unique_ptr<Synth> synth_;
  std::mutex mu_;
  Cue cue_, logged_;
  ros::WallTime last_msg_wall_;
  double stale_s_ = 0.5, max_gap_s_ = 5.0, wav_flush_s_ = 1.0;
  std::string wav_path_, device_;
  WavWriter wav_;
  bool have_pos_ = false;
  ros::Time pos_stamp_;
  double frac_ = 0.0;
  size_t since_flush_ = 0;
  std::vector<int16_t> buf_;
  AlsaOut alsa_;
  std::atomic<bool> running_{true};
  std::thread player_;
};

void onSigterm(int) { ros::requestShutdown(); }

}  // namespace

int main(int argc, char** argv) {
  const int rc = twv::handleRosToolArgs(argc, argv, "alert_cues", printHelp);
  if (rc >= 0) return rc;
  ros::init(argc, argv, "alert_cues");
  std::signal(SIGTERM, onSigterm);
  ros::NodeHandle nh, pnh("~");
  try {
    AlertCues node(nh, pnh);
    ros::spin();
  } catch (const std::exception& e) {
    ROS_FATAL("alert_cues: %s", e.what());
    return 1;
  }
  return 0;
}
