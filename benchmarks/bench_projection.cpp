/// \file
/// bench_projection: speed and consistency of lcec's virtual camera (render into LIP + LDP +
/// depth + index map) on a 120k-point KITTI scan at 1242 x 375.
///
/// Data: frame 0 of kitti_raw_2011_09_26 under LCEC_DATA_DIR (or the default ../shared/data)
/// at the ground-truth extrinsic; a synthetic 120k-point 64-beam scan with KITTI intrinsics
/// when the data (or lcec::io) is absent. Times: std::chrono::steady_clock around the call
/// alone, median over 200 renders after one warm-up, single thread. Cases:
///   1. Renderer reused across calls (buffers kept, only touched pixels reset);
///   2. fresh lcec::render() each call (allocates and clears the images);
///   3. with OpenCV: cv::projectPoints on the same points + a z-buffer loop (the peer), which
///      resets only the pixels it wrote last call, as case 1 does: the ratio compares these;
///   4. the same peer clearing its whole z-buffer and index map each call instead: what a
///      full clear costs it (printed beside the ratio, not used for it).
/// The peer writes a z-buffer and an index map only (lcec also writes LIP, LDP and depth), so
/// every ratio leans towards the peer. Both sides run on one thread (lcec's renderer has no
/// threads, cv::setNumThreads(1)).
/// Consistency, the same measure for every case: pixels whose index map differs from case 1's
/// (1 and 2 must be identical; OpenCV differs only where rounding or tie rules differ).
/// Exit status 1 when 1 and 2 differ or the goal is missed, after printing everything.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <sys/stat.h>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/point_traits.hpp"
#include "lcec/core/random.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/projection/virtual_camera.hpp"

#if defined(LCEC_BENCH_HAVE_IO)
#include "lcec/io/kitti.hpp"
#include "lcec/io/lidar_bin.hpp"
#endif

#if defined(LCEC_HAVE_OPENCV)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wcast-qual"
#pragma GCC diagnostic ignored "-Woverloaded-virtual"
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/version.hpp>
#pragma GCC diagnostic pop
#endif

#include "bench_timing.hpp"

namespace {

using Clock = std::chrono::steady_clock;

using lcec::bench::median_ms;

// 64 beams from +2 to -24.8 deg, 1875 azimuth steps: ~120k points of a street-like scene
// (ground at -1.73 m, walls at 6-30 m).
std::vector<lcec::PointXYZI> synthetic_scan() {
  lcec::Random random(7);
  std::vector<lcec::PointXYZI> cloud;
  for (int beam = 0; beam < 64; ++beam) {
    const double elevation = (2.0 - 26.8 * beam / 63.0) * M_PI / 180;
    for (int a = 0; a < 1875; ++a) {
      const double azimuth = 2 * M_PI * a / 1875;
      const double dx = std::cos(elevation) * std::cos(azimuth), dy = std::cos(elevation) * std::sin(azimuth), dz = std::sin(elevation);
      double range = 6 + 24 * std::abs(std::sin(3 * azimuth)) + random.uniform(-0.05, 0.05);
      if (dz < 0) range = std::min(range, -1.73 / dz);
      cloud.push_back({float(range * dx), float(range * dy), float(range * dz), float(random.uniform(0, 1))});
    }
  }
  return cloud;
}

std::string data_dir() {
  if (const char* env = std::getenv("LCEC_DATA_DIR"); env != nullptr && *env != '\0') return env;
#if defined(LCEC_DEFAULT_DATA_DIR)
  return LCEC_DEFAULT_DATA_DIR;
#else
  return "../shared/data";
#endif
}

}  // namespace

int main() {
#if defined(NDEBUG)
  std::printf("bench_projection (optimised build)\n");
#else
  std::printf("bench_projection (NOT an optimised build: times are meaningless; use -DCMAKE_BUILD_TYPE=Release)\n");
#endif
  lcec::PinholeCamerad camera(721.5377, 721.5377, 609.5593, 172.854, 1242, 375);
  lcec::Isometry3d T_camera_lidar = lcec::Isometry3d::Identity();
  // Front-facing: LiDAR x -> camera z, -y -> x, -z -> y.
  T_camera_lidar.linear() << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  T_camera_lidar.translation() = Eigen::Vector3d(0, -0.08, -0.27);
  std::vector<lcec::PointXYZI> cloud;
  std::string source = "synthetic 64-beam scan";
#if defined(LCEC_BENCH_HAVE_IO)
  const std::string drive = data_dir() + "/kitti_raw_2011_09_26";
  struct stat info {};
  if (::stat(drive.c_str(), &info) == 0 && S_ISDIR(info.st_mode)) {
    const lcec::FrameSequence sequence = lcec::open_kitti_raw(drive);
    camera = sequence.calibration.camera;
    T_camera_lidar = sequence.calibration.T_camera_lidar;
    cloud = lcec::read_velodyne_bin(sequence.lidar_files.at(0));
    source = "KITTI raw " + sequence.name + " frame " + sequence.frame_ids.at(0);
  }
#endif
  if (cloud.empty()) cloud = synthetic_scan();
  std::printf("data: %s, %zu points, image %dx%d, 200 renders, single thread\n", source.c_str(), cloud.size(), camera.width(), camera.height());

  const int runs = 200;
  lcec::Renderer<double> renderer;
  const double t_reuse = median_ms(runs, [&] { renderer.render(cloud, camera, T_camera_lidar); });
  const lcec::VirtualViewd reused = renderer.view();
  lcec::VirtualViewd fresh;
  const double t_fresh = median_ms(runs, [&] { fresh = lcec::render(cloud, camera, T_camera_lidar); });
  int differ = 0;
  for (std::size_t k = 0; k < fresh.index.size(); ++k) differ += fresh.index.data()[k] != reused.index.data()[k] ? 1 : 0;
  std::printf("%-44s %9s %10s %10s %12s\n", "case", "median ms", "imaged", "pixels", "consistency");
  std::printf("%-44s %9.4f %10d %10d %12s\n", "lcec Renderer (reused buffers)", t_reuse, reused.points_imaged, reused.pixels_filled, "reference");
  std::printf("%-44s %9.4f %10d %10d %6d diff\n", "lcec::render (fresh each call)", t_fresh, fresh.points_imaged, fresh.pixels_filled, differ);

  // Float renderer on the same data (same camera in float).
  const lcec::PinholeCameraf camera_f = camera.cast<float>();
  const lcec::Isometry3f T_f = T_camera_lidar.cast<float>();
  lcec::Renderer<float> renderer_f;
  const double t_float = median_ms(runs, [&] { renderer_f.render(cloud, camera_f, T_f); });
  int differ_f = 0;
  for (std::size_t k = 0; k < fresh.index.size(); ++k) differ_f += renderer_f.view().index.data()[k] != reused.index.data()[k] ? 1 : 0;
  std::printf("%-44s %9.4f %10d %10d %6d diff (float rounding)\n", "lcec Renderer<float> (reused buffers)", t_float, renderer_f.view().points_imaged,
              renderer_f.view().pixels_filled, differ_f);

#if defined(LCEC_HAVE_OPENCV)
  cv::setNumThreads(1);
  std::vector<cv::Point3f> object;
  object.reserve(cloud.size());
  for (const auto& p : cloud) object.emplace_back(p.x, p.y, p.z);
  cv::Mat K = (cv::Mat_<double>(3, 3) << camera.fx(), 0, camera.cx(), 0, camera.fy(), camera.cy(), 0, 0, 1);
  const Eigen::Matrix3d R = T_camera_lidar.linear();
  cv::Mat Rm = (cv::Mat_<double>(3, 3) << R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2));
  cv::Mat rvec;
  cv::Rodrigues(Rm, rvec);
  const Eigen::Vector3d t = T_camera_lidar.translation();
  cv::Mat tvec = (cv::Mat_<double>(3, 1) << t.x(), t.y(), t.z());
  const int w = camera.width(), h = camera.height();
  std::vector<cv::Point2f> projected;
  std::vector<float> zbuffer(static_cast<std::size_t>(w * h), std::numeric_limits<float>::infinity());
  std::vector<std::int32_t> index(static_cast<std::size_t>(w * h), -1);
  std::vector<std::size_t> written;  // pixels the last touched-only call wrote, as lcec's Renderer keeps
  const auto peer = [&](bool full_clear) {
    cv::projectPoints(object, rvec, tvec, K, cv::noArray(), projected);
    if (full_clear) {
      std::fill(zbuffer.begin(), zbuffer.end(), std::numeric_limits<float>::infinity());
      std::fill(index.begin(), index.end(), -1);
    } else {
      for (const std::size_t k : written) {
        zbuffer[k] = std::numeric_limits<float>::infinity();
        index[k] = -1;
      }
    }
    written.clear();
    for (std::size_t i = 0; i < object.size(); ++i) {
      const cv::Point3f& p = object[i];
      const double z = R(2, 0) * p.x + R(2, 1) * p.y + R(2, 2) * p.z + t.z();
      if (!(z > 0.1)) continue;
      const int px = static_cast<int>(std::floor(projected[i].x + 0.5f)), py = static_cast<int>(std::floor(projected[i].y + 0.5f));
      if (px < 0 || py < 0 || px >= w || py >= h) continue;
      const std::size_t k = static_cast<std::size_t>(py * w + px);
      if (static_cast<float>(z) < zbuffer[k]) {
        if (!full_clear && index[k] < 0) written.push_back(k);
        zbuffer[k] = static_cast<float>(z);
        index[k] = static_cast<std::int32_t>(i);
      }
    }
  };
  const auto differ_from_reference = [&] {
    int count = 0;
    for (std::size_t k = 0; k < index.size(); ++k) count += index[k] != reused.index.data()[k] ? 1 : 0;
    return count;
  };
  // Touched-only first: a full-clear call leaves `written` empty, so it must come last.
  const double t_cv = median_ms(runs, [&] { peer(false); });
  const int differ_cv = differ_from_reference();
  const double t_cv_clear = median_ms(runs, [&] { peer(true); });
  const int differ_cv_clear = differ_from_reference();
  std::printf("%-44s %9.4f %10s %10s %6d diff (float pixels)\n", ("OpenCV " CV_VERSION " projectPoints + z-buffer"), t_cv, "-", "-", differ_cv);
  std::printf("%-44s %9.4f %10s %10s %6d diff (float pixels)\n", "  the same, clearing the whole image", t_cv_clear, "-", "-", differ_cv_clear);
  std::printf("like for like: same points, camera and pose, 1 thread each; lcec Renderer and the OpenCV peer both reset only the pixels\n"
              "  they wrote last call (the peer fills z + index only, lcec also LIP/LDP/depth)\n");
  std::printf("ratio OpenCV / lcec Renderer, both resetting touched pixels: %.1fx (peer clearing the whole image instead: %.1fx)\n",
              t_cv / t_reuse, t_cv_clear / t_reuse);
#else
  std::printf("OpenCV not found: peer comparison skipped\n");
#endif
  const bool goal_met = t_reuse <= 0.15;
  std::printf("goal: <= 0.15 ms per 1242x375 view (120k points, -O2, no -march=native): %s (%.4f ms)\n", goal_met ? "MET" : "NOT MET",
              t_reuse);
  if (differ != 0) std::printf("FAILED: lcec::render and the reused Renderer differ in %d pixels\n", differ);
  if (!goal_met) std::printf("missed goal: lcec Renderer <= 0.15 ms per view\n");
  return differ == 0 && goal_met ? 0 : 1;
}
