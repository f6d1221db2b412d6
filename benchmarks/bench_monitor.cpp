/// The miscalibration monitor's protocol (issue 13) on the shared KITTI raw and KITTI-360
/// drives (10 frames each, from ../shared/data or LCEC_DATA_DIR) and the synthetic street
/// (20 scenes): the truth perturbed by 0.5 deg / 5 cm and by 1 deg / 10 cm about random axes
/// (the levels), and by 2 deg / 20 cm and 5 deg / 50 cm (a knocked camera, beyond the
/// per-frame alignment's 10 px first tau at KITTI's focal length) (`trials` seeds per level, each starting at another frame and cycling through the drive),
/// the share detected as `drifted` within 10 frames and the mean delay; at the truth, the share
/// of decided frames called `drifted` (false alarms) over every start; a knock mid-stream (10
/// frames at the truth, then the clouds moved by the knock, as a bumped camera sees them: the
/// share detected within 10 frames after it, the mean delay, and the alarms before it); and the time per frame
/// on one thread of push(cloud, image) in a stream (median and max; edge preparation, the
/// frame's alignment and the test), and of the alignment and test alone.
///   bench_monitor [trials per level, default 20]
#include <lcec/core/metrics.hpp>
#include <lcec/core/random.hpp>
#include <lcec/pipeline/monitor.hpp>
#include <lcec/sim/street.hpp>

#ifdef LCEC_BENCH_HAVE_IO
#include <lcec/io.hpp>
#endif

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

struct Drive {
  std::string name;
  lcec::PinholeCamerad camera;
  lcec::Isometry3d truth;
  std::vector<std::vector<lcec::PointXYZI>> clouds;
  std::vector<lcec::Image<lcec::Rgb8>> images;
};

/// Frames until the first `drifted` decision (0 = none within `frames`).
int detection_delay(const std::vector<lcec::EdgeFrame<double>>& prepared, const lcec::PinholeCamerad& camera, const lcec::Isometry3d& T,
                    std::size_t start, int frames) {
  lcec::MiscalibrationMonitor<double> monitor(camera, T);
  for (int k = 0; k < frames; ++k) {
    if (monitor.push(prepared[(start + static_cast<std::size_t>(k)) % prepared.size()]).decision == lcec::MonitorDecision::drifted) return k + 1;
  }
  return 0;
}

/// Frames after the knock until the first `drifted` (0 = none within `frames`): `calibrated`
/// frames at the truth first (their decisions added to `decided_before`, their alarms to
/// `alarms_before`), then the next `frames`
/// with every cloud moved by Delta = knocked^-1 truth, so that the truth now sees them wrong
/// by the knock.
int knock_delay(const Drive& drive, const std::vector<lcec::EdgeFrame<double>>& prepared, const lcec::MonitorOptions& options,
                const lcec::Isometry3d& knocked, std::size_t start, int calibrated, int frames, int& decided_before, int& alarms_before,
                lcec::Renderer<double>& renderer) {
  lcec::MiscalibrationMonitor<double> monitor(drive.camera, drive.truth, options);
  const std::size_t n = prepared.size();
  for (int k = 0; k < calibrated; ++k) {
    const lcec::MonitorDecision decision = monitor.push(lcec::EdgeFrame<double>(prepared[(start + static_cast<std::size_t>(k)) % n])).decision;
    decided_before += decision != lcec::MonitorDecision::not_enough_evidence;
    alarms_before += decision == lcec::MonitorDecision::drifted;
  }
  const lcec::Isometry3f delta = (knocked.inverse() * drive.truth).cast<float>();
  for (int k = 0; k < frames; ++k) {
    const std::size_t f = (start + static_cast<std::size_t>(calibrated + k)) % n;
    std::vector<lcec::PointXYZI> moved = drive.clouds[f];
    for (lcec::PointXYZI& p : moved) {
      const Eigen::Vector3f q = delta * Eigen::Vector3f(p.x, p.y, p.z);
      p.x = q.x();
      p.y = q.y();
      p.z = q.z();
    }
    const lcec::EdgeFrame<double> frame = lcec::prepare_edge_frame(moved, drive.images[f], drive.camera, monitor.view(), options.edges, renderer);
    if (monitor.push(frame).decision == lcec::MonitorDecision::drifted) return k + 1;
  }
  return 0;
}

void run(const Drive& drive, int trials) {
  lcec::MonitorOptions options;
  options.edges.num_threads = 1;
  const lcec::MiscalibrationMonitor<double> at_truth(drive.camera, drive.truth, options);
  // The host's cost: push(cloud, image) as a stream uses it (prepare, align, decide; the
  // frame freed after), over two passes through the drive, the second one timed.
  std::vector<double> push_ms;
  {
    lcec::MiscalibrationMonitor<double> stream(drive.camera, drive.truth, options);
    for (int pass = 0; pass < 2; ++pass) {
      for (std::size_t f = 0; f < drive.clouds.size(); ++f) {
        const auto t0 = std::chrono::steady_clock::now();
        stream.push(drive.clouds[f], drive.images[f]);
        if (pass == 1) push_ms.push_back(1e3 * seconds_since(t0));
      }
    }
  }
  std::sort(push_ms.begin(), push_ms.end());
  std::vector<lcec::EdgeFrame<double>> prepared;  // for the trials below, prepared once
  lcec::Renderer<double> renderer;
  for (std::size_t f = 0; f < drive.clouds.size(); ++f) {
    prepared.push_back(lcec::prepare_edge_frame(drive.clouds[f], drive.images[f], drive.camera, at_truth.view(), options.edges, renderer));
  }
  const std::size_t n = prepared.size();
  // At the truth: every start, 3 passes through the drive.
  int decided = 0, alarms = 0;
  double push_s = 0;
  int pushes = 0;
  for (std::size_t start = 0; start < n; ++start) {
    lcec::MiscalibrationMonitor<double> monitor(drive.camera, drive.truth, options);
    for (std::size_t k = 0; k < 3 * n; ++k) {
      lcec::EdgeFrame<double> frame = prepared[(start + k) % n];
      const auto t0 = std::chrono::steady_clock::now();
      const lcec::MonitorReport report = monitor.push(std::move(frame));
      push_s += seconds_since(t0);
      ++pushes;
      if (report.decision == lcec::MonitorDecision::not_enough_evidence) continue;
      ++decided;
      alarms += report.decision == lcec::MonitorDecision::drifted;
    }
  }
  std::printf("%s: %zu frames; at the truth %d of %d decided frames drifted (false alarms %.1f %%); per frame (1 thread): push(cloud, image) median %.1f ms, "
              "max %.1f ms, of which the alignment and test %.1f ms\n",
              drive.name.c_str(), n, alarms, decided, decided ? 100.0 * alarms / decided : 0.0, push_ms[push_ms.size() / 2], push_ms.back(),
              1e3 * push_s / pushes);
  for (const auto& [deg, m] : {std::pair{0.5, 0.05}, std::pair{1.0, 0.1}, std::pair{2.0, 0.2}, std::pair{5.0, 0.5}}) {
    int detected = 0, delay_sum = 0;
    for (int trial = 0; trial < trials; ++trial) {
      lcec::Random random(static_cast<std::uint64_t>(trial) + 1);
      const lcec::Isometry3d T = lcec::perturbed_pose(drive.truth, deg, m, random);
      const int delay = detection_delay(prepared, drive.camera, T, static_cast<std::size_t>(trial) % n, 10);
      if (delay > 0) {
        ++detected;
        delay_sum += delay;
      }
    }
    std::printf("  perturbed %.1f deg / %.2f m: detected within 10 frames in %d of %d trials (%.0f %%), mean delay %.1f frames\n", deg, m, detected,
                trials, 100.0 * detected / trials, detected ? static_cast<double>(delay_sum) / detected : 0.0);
  }
  for (const auto& [deg, m] : {std::pair{0.5, 0.05}, std::pair{1.0, 0.1}, std::pair{2.0, 0.2}}) {
    int detected = 0, delay_sum = 0, decided_before = 0, alarms_before = 0;
    for (int trial = 0; trial < trials; ++trial) {
      lcec::Random random(static_cast<std::uint64_t>(trial) + 1);
      const lcec::Isometry3d knocked = lcec::perturbed_pose(drive.truth, deg, m, random);
      const int delay = knock_delay(drive, prepared, options, knocked, static_cast<std::size_t>(trial) % n, 10, 10, decided_before, alarms_before, renderer);
      if (delay > 0) {
        ++detected;
        delay_sum += delay;
      }
    }
    std::printf("  knocked %.1f deg / %.2f m after 10 frames at the truth: detected within 10 frames in %d of %d trials (%.0f %%), mean delay %.1f frames; "
                "%d of %d decisions before the knock drifted\n",
                deg, m, detected, trials, 100.0 * detected / trials, detected ? static_cast<double>(delay_sum) / detected : 0.0, alarms_before,
                decided_before);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const int trials = argc > 1 ? std::atoi(argv[1]) : 20;
  if (trials < 1) {
    std::fprintf(stderr, "usage: bench_monitor [trials per level >= 1]\n");
    return 2;
  }
  try {
    std::vector<Drive> drives;
#ifdef LCEC_BENCH_HAVE_IO
    const char* env = std::getenv("LCEC_DATA_DIR");
    const std::string data = (env != nullptr && *env != '\0') ? env : LCEC_DEFAULT_DATA_DIR;
    for (const bool kitti360 : {false, true}) {
      const std::string dir = data + (kitti360 ? "/kitti360_2013_05_28" : "/kitti_raw_2011_09_26");
      try {
        const lcec::FrameSequence sequence = kitti360 ? lcec::open_kitti360(dir) : lcec::open_kitti_raw(dir);
        Drive drive{kitti360 ? "KITTI-360" : "KITTI raw", sequence.calibration.camera, sequence.calibration.T_camera_lidar, {}, {}};
        for (std::size_t f = 0; f < sequence.size(); ++f) {
          drive.clouds.push_back(lcec::read_velodyne_bin(sequence.lidar_files[f]));
          drive.images.push_back(lcec::read_image_rgb(sequence.image_files[f]));
        }
        drives.push_back(std::move(drive));
      } catch (const lcec::Error& e) {
        std::printf("%s: skipped (%s)\n", dir.c_str(), e.what());
      }
    }
#endif
    lcec::sim::StreetOptions street;
    street.scenes = 20;
    lcec::sim::StreetSequence sequence = lcec::sim::make_street_sequence(street);
    Drive sim{"synthetic street (64 beams, 20 scenes)", sequence.camera, sequence.T_camera_lidar, {}, {}};
    for (lcec::sim::SimScene& scene : sequence.scenes) {
      sim.clouds.push_back(std::move(scene.cloud));
      sim.images.push_back(std::move(scene.image));
    }
    drives.push_back(std::move(sim));
    for (const Drive& drive : drives) run(drive, trials);
  } catch (const lcec::Error& e) {
    std::fprintf(stderr, "bench_monitor: %s\n", e.what());
    return 1;
  }
  return 0;
}
