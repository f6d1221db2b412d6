/// OnlineCalibrator (issue 15) as a host streams it, in sync mode (work_until_idle() after each
/// push, so every number but the times is deterministic), on
///   synthetic  the street, 24 scenes 3.5 m apart, seed 3 (seeds 0-2 tuned the defaults), pushed
///              with their poses at 10 Hz, and a red light: frame 8's scene pushed 6 more times;
///   kitti-raw  the 10 shared KITTI raw frames in order (0.4 s apart, no poses);
///   kitti360   the 10 shared KITTI-360 frames (0.5 s apart, no poses);
/// (KITTI from ../shared/data or LCEC_DATA_DIR; a set whose data is missing is skipped with a
/// note). Per set: push()'s time on the host's thread (median, 99th percentile, max) and the
/// work after it (median, max, total); the process's memory high-water mark (ru_maxrss, before
/// streaming and at the end; process-wide, so a set run alone gives its own); the estimate's
/// error against the truth after 5, 10 and 20 pushed frames and at the end, with its status
/// and verdict; and a batch Calibrator<double> solve on exactly the frames the online
/// calibrator kept (status().kept_frames, in its scene order), its error, status and time:
/// the goal is an error after 10 selected frames as good as the batch result on the
/// same frames. Two threads for both (the results do not depend on the count).
///   bench_online [synthetic] [kitti-raw] [kitti360]      (default: all three)
#include <lcec/core/metrics.hpp>
#include <lcec/pipeline/calibrator.hpp>
#include <lcec/pipeline/online_calibrator.hpp>
#include <lcec/sim/street.hpp>

#ifdef LCEC_BENCH_HAVE_IO
#include <lcec/io.hpp>
#endif

#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string>
#include <vector>

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

/// The process's resident-set high-water mark, MB (Linux reports ru_maxrss in KiB).
double max_rss_mb() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;
}

/// Nearest-rank percentile of `values` (sorted here), p in (0, 100].
double percentile(std::vector<double> values, double p) {
  std::sort(values.begin(), values.end());
  const auto rank = static_cast<std::size_t>(std::ceil(p / 100.0 * static_cast<double>(values.size())));
  return values[std::min(values.size(), std::max<std::size_t>(rank, 1)) - 1];
}

struct Stream {
  struct Push {
    std::size_t data = 0;  // index into clouds / images
    double timestamp = 0;  // s
    std::optional<lcec::Isometry3d> T_world_lidar;
  };
  std::string name;
  lcec::PinholeCamerad camera;
  lcec::Isometry3d truth;
  std::vector<std::vector<lcec::PointXYZI>> clouds;
  std::vector<lcec::Image<lcec::Rgb8>> images;
  std::vector<Push> pushes;
};

Stream synthetic_stream() {
  lcec::sim::StreetOptions options;
  options.scenes = 24;
  options.scene_spacing_m = 3.5;
  options.supersample = 1;
  options.seed = 3;  // seeds 0-2 are the tuning seeds
  lcec::sim::StreetSequence sequence = lcec::sim::make_street_sequence(options);
  Stream stream{"synthetic street (24 scenes 3.5 m apart, seed 3, poses, red light of 6 frames after frame 8)", sequence.camera, sequence.T_camera_lidar, {}, {}, {}};
  for (std::size_t k = 0; k < sequence.scenes.size(); ++k) {
    lcec::sim::SimScene& scene = sequence.scenes[k];
    stream.clouds.push_back(std::move(scene.cloud));
    stream.images.push_back(std::move(scene.image));
    for (int copy = 0; copy < (k == 8 ? 7 : 1); ++copy) {
      stream.pushes.push_back({k, 0.1 * static_cast<double>(stream.pushes.size()), scene.T_world_lidar});
    }
  }
  return stream;
}

#ifdef LCEC_BENCH_HAVE_IO
Stream kitti_stream(bool kitti360, const std::string& dir) {
  const lcec::FrameSequence sequence = kitti360 ? lcec::open_kitti360(dir) : lcec::open_kitti_raw(dir);
  Stream stream{std::string(kitti360 ? "KITTI-360" : "KITTI raw") + " (" + std::to_string(sequence.size()) + " frames, no poses)",
                sequence.calibration.camera, sequence.calibration.T_camera_lidar, {}, {}, {}};
  for (std::size_t f = 0; f < sequence.size(); ++f) {
    stream.clouds.push_back(lcec::read_velodyne_bin(sequence.lidar_files[f]));
    stream.images.push_back(lcec::read_image_rgb(sequence.image_files[f]));
    // 10 Hz drives whose frame ids count the recorded frames: id n at n / 10 s.
    stream.pushes.push_back({f, 0.1 * std::strtod(sequence.frame_ids[f].c_str(), nullptr), std::nullopt});
  }
  return stream;
}
#endif

std::string estimate_text(const lcec::CalibrationResult<double>& r, const lcec::Isometry3d& truth) {
  char text[200];
  if (r.status == lcec::CalibrationStatus::no_scenes) return "no_scenes (no solve yet)";
  const lcec::CalibrationError<double> e = lcec::calibration_error(r.T_camera_lidar, truth);
  std::snprintf(text, sizeof text, "e_r %.3f deg, e_t %.4f m, %s, verdict %s", e.rotation_deg, e.translation_m, lcec::to_string(r.status),
                lcec::to_string(r.quality.verdict));
  return text;
}

void run(const Stream& stream) {
  lcec::CalibrationOptions options;
  options.num_threads = 2;
  lcec::OnlineOptions online_options;
  online_options.monitor_options.edges.num_threads = 2;  // not set by CalibrationOptions::num_threads
  lcec::OnlineCalibrator<double> online(stream.camera, options, online_options);

  std::printf("\n%s: %zu pushes\n", stream.name.c_str(), stream.pushes.size());
  const double rss_before = max_rss_mb();
  std::vector<double> push_ms, work_s;
  std::vector<std::string> checkpoints;
  for (std::size_t k = 0; k < stream.pushes.size(); ++k) {
    const Stream::Push& p = stream.pushes[k];
    const std::vector<lcec::PointXYZI>& cloud = stream.clouds[p.data];
    const lcec::Image<lcec::Rgb8>& image = stream.images[p.data];
    const Clock::time_point t_push = Clock::now();
    const lcec::PushReport report = p.T_world_lidar ? online.push(cloud, image, p.timestamp, *p.T_world_lidar) : online.push(cloud, image, p.timestamp);
    push_ms.push_back(1e3 * seconds_since(t_push));
    const Clock::time_point t_work = Clock::now();
    const std::vector<lcec::WorkReport> reports = online.work_until_idle();
    work_s.push_back(seconds_since(t_work));
    std::string did;
    for (const lcec::WorkReport& w : reports) {
      if (w.kind == lcec::WorkKind::assessed) did += std::string(" | ") + (w.message.rfind("kept", 0) == 0 ? "kept" : "not kept");
      if (w.kind == lcec::WorkKind::solved) did += " | solved " + w.message.substr(0, w.message.find(" ("));  // "N scenes: status"
      if (w.kind == lcec::WorkKind::monitored) did += " | monitor " + w.message.substr(0, w.message.find(':'));
    }
    std::printf("  frame %2zu t %5.2f s: %-9s push %6.2f ms, work %5.2f s%s\n", k, p.timestamp, lcec::to_string(report.action), push_ms.back(), work_s.back(),
                did.c_str());
    const std::size_t pushed = k + 1;
    if (pushed == 5 || pushed == 10 || pushed == 20) {
      checkpoints.push_back("after " + std::to_string(pushed) + " frames: " + estimate_text(online.estimate(), stream.truth));
    }
  }
  const double rss_end = max_rss_mb();
  const lcec::CalibrationResult<double> final_estimate = online.estimate();
  const lcec::OnlineStatus status = online.status();

  std::vector<double> sorted_work = work_s;
  std::sort(sorted_work.begin(), sorted_work.end());
  double work_total = 0;
  for (const double s : work_s) work_total += s;
  std::printf("  push() on the host's thread: median %.2f ms, p99 %.2f ms, max %.2f ms\n", percentile(push_ms, 50), percentile(push_ms, 99),
              percentile(push_ms, 100));
  std::printf("  work after each push: median %.2f s, max %.2f s, total %.1f s\n", percentile(work_s, 50), sorted_work.back(), work_total);
  std::printf("  memory high-water mark (ru_maxrss): %.0f MB before streaming, %.0f MB at the end\n", rss_before, rss_end);
  for (const std::string& line : checkpoints) std::printf("  %s\n", line.c_str());
  std::printf("  final (%d frames): %s\n", status.frames, estimate_text(final_estimate, stream.truth).c_str());
  std::string kept;
  for (const int f : status.kept_frames) kept += (kept.empty() ? "" : " ") + std::to_string(f);
  std::printf("  counters: %d candidates, %d superseded, %d solves, %d recalibrations; kept frames: %s\n", status.candidates, status.superseded,
              status.solves, status.recalibrations, kept.c_str());
  if (status.kept_frames.empty()) {
    std::printf("  batch: no kept frames to compare with\n");
    return;
  }
  if (status.recalibrations > 0) std::printf("  note: the online calibrator re-calibrated, its prior centred on an earlier estimate; the batch uses the default prior\n");

  // The batch solve on exactly the kept frames, in the online calibrator's scene order.
  const Clock::time_point t_batch = Clock::now();
  lcec::Calibrator<double> batch(stream.camera, options);
  for (const int f : status.kept_frames) {
    const Stream::Push& p = stream.pushes[static_cast<std::size_t>(f)];
    batch.add_scene(stream.clouds[p.data], stream.images[p.data]);
  }
  const lcec::CalibrationResult<double> batch_result = batch.solve();
  const double batch_s = seconds_since(t_batch);
  std::printf("  batch Calibrator on the %zu kept frames: %s, %.1f s\n", status.kept_frames.size(), estimate_text(batch_result, stream.truth).c_str(), batch_s);
  if (final_estimate.status != lcec::CalibrationStatus::no_scenes) {
    const lcec::CalibrationError<double> d = lcec::calibration_error(final_estimate.T_camera_lidar, batch_result.T_camera_lidar);
    std::printf("  online final vs batch: %.2e deg, %.2e m apart\n", d.geodesic_deg, d.translation_m);
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> sets;
  for (int i = 1; i < argc; ++i) {
    const std::string set = argv[i];
    if (set != "synthetic" && set != "kitti-raw" && set != "kitti360") {
      std::fprintf(stderr, "bench_online: unknown set '%s'\nusage: bench_online [synthetic] [kitti-raw] [kitti360]\n", set.c_str());
      return 2;
    }
    sets.push_back(set);
  }
  if (sets.empty()) sets = {"synthetic", "kitti-raw", "kitti360"};
  std::printf("bench_online: sync mode (work_until_idle after each push), 2 threads; memory high-water mark at start %.0f MB\n", max_rss_mb());
  try {
    for (const std::string& set : sets) {
      if (set == "synthetic") {
        run(synthetic_stream());
        continue;
      }
#ifdef LCEC_BENCH_HAVE_IO
      const char* env = std::getenv("LCEC_DATA_DIR");
      const std::string data = (env != nullptr && *env != '\0') ? env : LCEC_DEFAULT_DATA_DIR;
      const bool kitti360 = set == "kitti360";
      const std::string dir = data + (kitti360 ? "/kitti360_2013_05_28" : "/kitti_raw_2011_09_26");
      std::optional<Stream> stream;
      try {
        stream = kitti_stream(kitti360, dir);
      } catch (const lcec::Error& e) {
        std::printf("\n%s: skipped (%s)\n", dir.c_str(), e.what());
      }
      if (stream) run(*stream);
#else
      std::printf("\n%s: skipped (built without lcec::io)\n", set.c_str());
#endif
    }
  } catch (const lcec::Error& e) {
    std::fprintf(stderr, "bench_online: %s\n", e.what());
    return 1;
  }
  return 0;
}
