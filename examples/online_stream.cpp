// lcec-online-stream: lcec::OnlineCalibrator as a SLAM or fusion host uses it. A drive is
// played as a stream at its frame rate: each frame is pushed (push() copies it and returns at
// once) while a worker thread of this program's own does the work (the miscalibration
// monitor, ranking candidate scenes, solves). One line per pushed frame shows what push() did
// and why, how long it held the host's thread, and the estimate at that moment against the
// ground truth, with the monitor's last decision.
//
//   lcec-online-stream                    the synthetic street (12 scenes, odometry poses, a
//                                         red light after scene 5), threaded, in real time
//   lcec-online-stream --sync             the same, work_until_idle() after every push
//   lcec-online-stream --sync --bump "1 0.05" --bump-at 20 --loops 3
//                                         the camera knocked by 1 deg / 5 cm at frame 20: the
//                                         monitor reports drift and the calibration starts over
//   lcec-online-stream --kitti-raw /work/shared/data/kitti_raw_2011_09_26
//
// Run `lcec-online-stream --help` for the flags. Exit codes: 0 done, 1 input error, 2 usage error.
#include <lcec/core/metrics.hpp>
#include <lcec/core/random.hpp>
#include <lcec/io.hpp>
#include <lcec/pipeline/online_calibrator.hpp>
#include <lcec/sim/street.hpp>

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "cli_numbers.hpp"

namespace {

using lcec_examples::parse_double;
using lcec_examples::parse_integer;
using lcec_examples::UsageError;

using Clock = std::chrono::steady_clock;

const char* const kHelp = R"(usage: lcec-online-stream [SOURCE] [OPTIONS]

Plays a drive as a stream into lcec::OnlineCalibrator at the drive's frame rate and prints,
per pushed frame, what push() did, the host-thread time of push() and the current estimate
(status, e_r / e_t against the ground truth, quality verdict) with the monitor's decision.

Sources (at most one):
  (none)              the synthetic street: 12 scenes 3.5 m apart at 10 Hz, pushed with their
                      odometry poses (novelty from travel), and a red light: scene 5 pushed
                      5 more times, which push() skips
    --seed S          the street's seed, also the bump axis's (default 0)
  --kitti-raw DIR     a KITTI raw drive (frames at their 10 Hz ids; no poses: novelty from
                      the images)
  --kitti360 DIR      a KITTI-360 drive (likewise)

Modes (one):
  --threaded          (default) a worker thread runs work() while this thread pushes at
                      the frame rate
    --speed X         play X times faster (default 1)
  --sync              work_until_idle() after every push, its work reports printed;
                      deterministic, and no waiting for the frame times

Stream:
  --loops N           play the drive N times in a row, timestamps continuing (default 1);
                      the frames of later loops are repeats, skipped until a re-calibration
  --bump "DEG M" --bump-at K
                      from pushed frame K on, every cloud is moved by a fixed rigid Delta
                      (DEG degrees about a random axis, M metres in a random direction,
                      seeded by --seed): the camera is knocked, the truth becomes
                      T_true Delta^-1, and the errors from frame K on are against it
  --help              this text

Try: lcec-online-stream --sync --bump "1 0.05" --bump-at 20 --loops 3
)";

struct Args {
  std::string source = "synthetic";  // synthetic, kitti-raw, kitti360
  std::string dir;
  std::uint64_t seed = 0;
  bool sync = false;
  double speed = 1.0;
  int loops = 1;
  std::optional<std::pair<double, double>> bump;  // degrees, metres
  long long bump_at = 0;
  bool help = false;
};

Args parse_args(int argc, char** argv) {
  const std::vector<std::string> switches = {"--threaded", "--sync", "--help"};
  const std::vector<std::string> valued = {"--kitti-raw", "--kitti360", "--seed", "--speed", "--loops", "--bump", "--bump-at"};
  const auto is_one_of = [](const std::string& s, const std::vector<std::string>& list) { return std::find(list.begin(), list.end(), s) != list.end(); };
  std::map<std::string, std::string> given;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (!is_one_of(flag, switches) && !is_one_of(flag, valued)) throw UsageError("unknown flag '" + flag + "'");
    if (given.count(flag)) throw UsageError(flag + " is given twice");
    std::string value;
    if (is_one_of(flag, valued)) {
      if (i + 1 >= argc) throw UsageError(flag + " needs a value");
      value = argv[++i];
    }
    given[flag] = value;
  }
  Args args;
  const auto has = [&](const char* flag) { return given.count(flag) > 0; };
  if (has("--help")) {
    args.help = true;
    return args;
  }
  if (has("--kitti-raw") && has("--kitti360")) throw UsageError("--kitti-raw and --kitti360: give one source");
  for (const char* flag : {"--kitti-raw", "--kitti360"}) {
    if (has(flag)) {
      args.source = std::string(flag).substr(2);
      args.dir = given[flag];
      if (args.dir.empty()) throw UsageError(std::string(flag) + ": the folder name is empty");
    }
  }
  if (has("--threaded") && has("--sync")) throw UsageError("--threaded and --sync: give one mode");
  args.sync = has("--sync");
  if (has("--speed")) {
    if (args.sync) throw UsageError("--speed applies only to --threaded (--sync does not wait for the frame times)");
    args.speed = parse_double("--speed", given["--speed"]);
    if (!(args.speed > 0 && args.speed <= 1e6)) throw UsageError("--speed: expected a factor in (0, 1e6], got '" + given["--speed"] + "'");
  }
  if (has("--seed")) args.seed = static_cast<std::uint64_t>(parse_integer("--seed", given["--seed"], 0, std::numeric_limits<long long>::max()));
  if (has("--loops")) args.loops = static_cast<int>(parse_integer("--loops", given["--loops"], 1, 1000));
  if (has("--bump") != has("--bump-at")) throw UsageError(has("--bump") ? "--bump needs --bump-at K" : "--bump-at needs --bump \"DEG M\"");
  if (has("--bump")) {
    std::vector<double> v;
    std::istringstream in(given["--bump"]);
    for (std::string token; in >> token;) v.push_back(parse_double("--bump", token));
    if (v.size() != 2 || !(v[0] >= 0 && v[0] <= 180) || !(v[1] >= 0 && v[1] <= 100)) {
      throw UsageError("--bump: expected \"DEG M\" with 0 <= DEG <= 180 and 0 <= M <= 100, got '" + given["--bump"] + "'");
    }
    args.bump = std::make_pair(v[0], v[1]);
    args.bump_at = parse_integer("--bump-at", given["--bump-at"], 0, 100000000);
  }
  return args;
}

/// One loop of the drive: the distinct frames' data, and the stream of pushes that refer to
/// them (the red light pushes one scene several times).
struct Drive {
  struct Push {
    std::size_t data = 0;    // index into clouds / images
    std::string name;        // "scene 5", or the frame id
    double timestamp = 0;    // s, within the loop
    std::optional<lcec::Isometry3d> T_world_lidar;
  };
  std::string description;
  lcec::PinholeCamerad camera;
  lcec::Isometry3d truth;
  std::vector<std::vector<lcec::PointXYZI>> clouds;
  std::vector<lcec::Image<lcec::Rgb8>> images;
  std::vector<Push> pushes;
  double loop_s = 0;  // loop L's timestamps are those of the first plus L * loop_s
};

Drive synthetic_drive(std::uint64_t seed) {
  lcec::sim::StreetOptions options;
  options.scenes = 12;
  options.scene_spacing_m = 3.5;
  options.supersample = 1;
  options.seed = seed;
  std::cerr << "generating the synthetic street (12 scenes, seed " << seed << ")...\n";
  lcec::sim::StreetSequence sequence = lcec::sim::make_street_sequence(options);
  Drive drive;
  drive.description = "synthetic street, 12 scenes 3.5 m apart at 10 Hz with poses, seed " + std::to_string(seed) + ", a red light after scene 5";
  drive.camera = sequence.camera;
  drive.truth = sequence.T_camera_lidar;
  constexpr double kPeriod = 0.1;  // 10 Hz
  for (std::size_t k = 0; k < sequence.scenes.size(); ++k) {
    lcec::sim::SimScene& scene = sequence.scenes[k];
    drive.clouds.push_back(std::move(scene.cloud));
    drive.images.push_back(std::move(scene.image));
    // The red light: scene 5 (same pose, same view) five more times.
    const int copies = k == 5 ? 6 : 1;
    for (int c = 0; c < copies; ++c) {
      const double t = kPeriod * static_cast<double>(drive.pushes.size());
      drive.pushes.push_back({k, "scene " + std::to_string(k) + (c > 0 ? " (red light)" : ""), t, scene.T_world_lidar});
    }
  }
  drive.loop_s = kPeriod * static_cast<double>(drive.pushes.size());
  return drive;
}

Drive kitti_drive(const Args& args) {
  const bool raw = args.source == "kitti-raw";
  const lcec::FrameSequence sequence = raw ? lcec::open_kitti_raw(args.dir) : lcec::open_kitti360(args.dir);
  Drive drive;
  drive.description = std::string(raw ? "KITTI raw" : "KITTI-360") + " '" + args.dir + "', " + std::to_string(sequence.size()) + " frames, no poses";
  drive.camera = sequence.calibration.camera;
  drive.truth = sequence.calibration.T_camera_lidar;
  // Both record at 10 Hz and number their frames: frame id n was taken at n / 10 s.
  constexpr double kPeriod = 0.1;
  std::cerr << "reading " << sequence.size() << " frames of '" << args.dir << "'...\n";
  for (std::size_t k = 0; k < sequence.size(); ++k) {
    drive.clouds.push_back(lcec::read_velodyne_bin(sequence.lidar_files[k]));
    drive.images.push_back(lcec::read_image_rgb(sequence.image_files[k]));
    double t = kPeriod * static_cast<double>(k);
    try {
      std::size_t used = 0;
      const long long id = std::stoll(sequence.frame_ids[k], &used);
      if (used == sequence.frame_ids[k].size()) t = kPeriod * static_cast<double>(id);
    } catch (const std::logic_error&) {
      // not a number: one period apart
    }
    if (!drive.pushes.empty() && !(t > drive.pushes.back().timestamp)) t = drive.pushes.back().timestamp + kPeriod;
    drive.pushes.push_back({k, sequence.frame_ids[k], t, std::nullopt});
  }
  const double span = drive.pushes.back().timestamp - drive.pushes.front().timestamp;
  const double period = drive.pushes.size() > 1 ? span / static_cast<double>(drive.pushes.size() - 1) : kPeriod;
  drive.loop_s = span + period;
  return drive;
}

std::vector<lcec::PointXYZI> moved(const std::vector<lcec::PointXYZI>& cloud, const lcec::Isometry3d& delta) {
  const Eigen::Matrix3f R = delta.linear().cast<float>();
  const Eigen::Vector3f t = delta.translation().cast<float>();
  std::vector<lcec::PointXYZI> out = cloud;
  for (lcec::PointXYZI& p : out) {
    const Eigen::Vector3f q = R * Eigen::Vector3f(p.x, p.y, p.z) + t;
    p.x = q.x();
    p.y = q.y();
    p.z = q.z();
  }
  return out;
}

/// printf into a std::string (the table's columns).
std::string format(const char* pattern, ...) __attribute__((format(printf, 1, 2)));
std::string format(const char* pattern, ...) {
  va_list list;
  va_start(list, pattern);
  va_list again;
  va_copy(again, list);
  const int size = std::vsnprintf(nullptr, 0, pattern, list);
  va_end(list);
  std::string text(static_cast<std::size_t>(std::max(size, 0)) + 1, '\0');
  std::vsnprintf(text.data(), text.size(), pattern, again);
  va_end(again);
  text.pop_back();
  return text;
}

/// "success     0.123   0.0123  reliable": the estimate's status, e_r (deg), e_t (m) against
/// `truth` and its verdict; dashes before the first solve.
std::string estimate_columns(const lcec::CalibrationResult<double>& estimate, const lcec::Isometry3d& truth) {
  if (estimate.status == lcec::CalibrationStatus::no_scenes) return format("%-17s %8s %8s  %-19s", "no_scenes", "-", "-", "-");
  const lcec::CalibrationError<double> e = lcec::calibration_error(estimate.T_camera_lidar, truth);
  return format("%-17s %8.3f %8.4f  %-19s", lcec::to_string(estimate.status), e.rotation_deg, e.translation_m, lcec::to_string(estimate.quality.verdict));
}

std::string work_line(const lcec::WorkReport& report) {
  std::string what = lcec::to_string(report.kind);
  if (report.frame >= 0) what += " frame " + std::to_string(report.frame);
  return format("        work: %s: %s (%.2f s)", what.c_str(), report.message.c_str(), report.seconds);
}

/// Prints whole lines from the pushing thread and the worker without interleaving them.
class Printer {
 public:
  void line(const std::string& text) {
    const std::lock_guard<std::mutex> lock(mutex_);
    std::cout << text << '\n' << std::flush;
  }

 private:
  std::mutex mutex_;
};

int run(const Args& args) {
  const Drive drive = args.source == "synthetic" ? synthetic_drive(args.seed) : kitti_drive(args);
  const std::size_t per_loop = drive.pushes.size();
  const std::size_t total = per_loop * static_cast<std::size_t>(args.loops);
  Printer out;
  out.line("source: " + drive.description);
  out.line(format("stream: %zu frames a loop, %d loop(s), %zu pushes; mode %s", per_loop, args.loops, total,
                  args.sync ? "--sync (work_until_idle after each push; a frame's line shows the estimate after its work)"
                            : format("--threaded (a worker thread, speed x%g; a frame's line shows the estimate when push() returned)", args.speed).c_str()));

  std::optional<lcec::Isometry3d> delta, bumped_truth;
  if (args.bump) {
    // The knocked extrinsic is the truth turned and moved by exactly DEG and M; the clouds
    // are moved by Delta = bumped^-1 T_true, p' = Delta p, so that the camera still sees
    // T_true p = bumped p'.
    lcec::Random random(args.seed);
    bumped_truth = lcec::perturbed_pose(drive.truth, args.bump->first, args.bump->second, random);
    delta = bumped_truth->inverse() * drive.truth;
    const lcec::CalibrationError<double> e = lcec::calibration_error(*bumped_truth, drive.truth);
    out.line(format("bump: from frame %lld on, every cloud is moved by Delta (%.3f deg, %.3f m); the truth becomes T_true Delta^-1, "
                    "e_r %.3f deg / e_t %.4f m from the original",
                    args.bump_at, args.bump->first, args.bump->second, e.rotation_deg, e.translation_m));
    if (args.bump_at >= static_cast<long long>(total)) out.line("bump: frame " + std::to_string(args.bump_at) + " is past the stream's end: no bump");
  }
  const auto truth_at = [&](long long frame) { return bumped_truth && frame >= args.bump_at ? *bumped_truth : drive.truth; };

  lcec::OnlineCalibrator<double> online(drive.camera);

  // The worker of --threaded: work() whenever there is work, else wait for a push.
  std::atomic<bool> stop{false};
  std::string worker_error;
  std::thread worker;
  if (!args.sync) {
    worker = std::thread([&] {
      try {
        while (!stop) {
          const lcec::WorkReport report = online.work();
          if (report.did_something()) {
            out.line(work_line(report));
          } else {
            online.wait_for_work(std::chrono::milliseconds(20));
          }
        }
      } catch (const std::exception& e) {
        worker_error = e.what();
        stop = true;
      }
    });
  }

  out.line(format("%5s %8s %9s  %-17s %8s %8s  %-19s  %-19s %5s  %s", "frame", "t (s)", "push (ms)", "estimate", "e_r deg", "e_t m", "verdict",
                  "monitor", "recal", "push(): action, reason"));
  std::vector<double> push_ms;
  const Clock::time_point start = Clock::now();
  const double t0 = drive.pushes.front().timestamp;
  for (std::size_t k = 0; k < total && !stop; ++k) {
    const Drive::Push& push = drive.pushes[k % per_loop];
    const double timestamp = push.timestamp + static_cast<double>(k / per_loop) * drive.loop_s;
    const long long frame = static_cast<long long>(k);
    const std::vector<lcec::PointXYZI>& cloud = drive.clouds[push.data];
    const std::vector<lcec::PointXYZI> bumped = delta && frame >= args.bump_at ? moved(cloud, *delta) : std::vector<lcec::PointXYZI>{};
    const std::vector<lcec::PointXYZI>& pushed = delta && frame >= args.bump_at ? bumped : cloud;
    if (!args.sync) {
      const auto due = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>((timestamp - t0) / args.speed));
      std::this_thread::sleep_until(due);
    }
    const Clock::time_point t_push = Clock::now();
    const lcec::PushReport report = push.T_world_lidar ? online.push(pushed, drive.images[push.data], timestamp, *push.T_world_lidar)
                                                       : online.push(pushed, drive.images[push.data], timestamp);
    push_ms.push_back(1e3 * std::chrono::duration<double>(Clock::now() - t_push).count());
    std::vector<lcec::WorkReport> work;
    if (args.sync) work = online.work_until_idle();
    const lcec::OnlineStatus status = online.status();
    out.line(format("%5d %8.3f %9.2f  %s  %-19s %5d  %s: %s%s", report.frame, timestamp, push_ms.back(), estimate_columns(online.estimate(), truth_at(frame)).c_str(),
                    lcec::to_string(status.monitor.decision), status.recalibrations, lcec::to_string(report.action), report.reason.c_str(),
                    (" [" + push.name + (delta && frame == args.bump_at ? ", the bump" : "") + "]").c_str()));
    for (const lcec::WorkReport& w : work) out.line(work_line(w));
  }

  if (!args.sync) {
    // Done pushing: wait until nothing is queued and no work() call is under way.
    for (lcec::OnlineStatus now = online.status(); !stop && (now.pending || now.working); now = online.status()) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    stop = true;
    worker.join();
    if (!worker_error.empty()) throw std::runtime_error("the worker: " + worker_error);
  }

  const lcec::CalibrationResult<double> estimate = online.estimate();
  const lcec::OnlineStatus status = online.status();
  const lcec::Isometry3d truth = truth_at(static_cast<long long>(total) - 1);
  std::cout << "\nfinal estimate: " << lcec::to_string(estimate.status) << (estimate.reason.empty() ? "" : " (" + estimate.reason + ")") << "\n";
  if (estimate.status != lcec::CalibrationStatus::no_scenes) {
    const auto u = estimate.uncertainty();
    std::cout << "  against the " << (bumped_truth && args.bump_at < static_cast<long long>(total) ? "bumped " : "") << "truth: "
              << lcec::calibration_error(estimate.T_camera_lidar, truth) << "\n"
              << "  quality: " << lcec::to_string(estimate.quality.verdict) << (estimate.quality.reason.empty() ? "" : " (" + estimate.quality.reason + ")") << "\n"
              << format("  1-sigma: rotation %.3f %.3f %.3f deg (camera x y z), camera centre %.4f %.4f %.4f m (cloud x y z), %s\n", u.rotation_deg.x(),
                        u.rotation_deg.y(), u.rotation_deg.z(), u.centre_m.x(), u.centre_m.y(), u.centre_m.z(),
                        u.from_prior ? "the prior's (not vouched for)" : "from the independent estimates")
              << "  T_camera_lidar:\n" << estimate.T_camera_lidar.matrix() << "\n";
  }
  std::string kept;
  for (const int f : status.kept_frames) kept += (kept.empty() ? "" : ", ") + std::to_string(f);
  std::cout << "kept frames (scene order): " << (kept.empty() ? "none" : kept) << "\n"
            << "counters: " << status.frames << " frames, " << status.candidates << " candidates, " << status.superseded << " superseded, "
            << status.scenes << " scenes kept, " << status.solves << " solves, " << status.recalibrations << " recalibrations\n"
            << "monitor: " << lcec::to_string(status.monitor.decision) << " ("
            << status.monitor.reason << ")\n";
  std::vector<double> sorted = push_ms;
  std::sort(sorted.begin(), sorted.end());
  std::cout << format("push() on the host's thread: median %.2f ms, max %.2f ms over %zu pushes\n", sorted[sorted.size() / 2], sorted.back(), sorted.size());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const Args args = parse_args(argc, argv);
    if (args.help) {
      std::cout << kHelp;
      return 0;
    }
    return run(args);
  } catch (const UsageError& e) {
    std::cerr << "lcec-online-stream: " << e.what() << "; see --help\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "lcec-online-stream: " << e.what() << "\n";
    return 1;
  }
}
