/// \file
/// bench_scan_patterns: the dense edge objective for each LiDAR the simulator has, with the
/// defaults and with the scan presets of pipeline/calibration_options.hpp (sparse_scan_options,
/// non_repetitive_scan_options). Synthetic street seed 3 (not a tuning seed of either preset),
/// 10 scenes, KITTI-like camera and mounting; the LiDAR edges of each scene from the
/// truth-levelled view, as the Calibrator extracts them. Per case:
///  - LiDAR edge points a scene and the share with a horizontal tangent (column jumps, and
///    row-jump points whose PCA found a horizontal run);
///  - lidar_edges time a scene (median over the 10 scenes, one thread);
///  - where the edge objective's minimum is: the refinement started from the truth (align_edges
///    without the global search) and its per-axis offset (rotation about the camera x, y, z
///    axes in deg; camera centre along the cloud's x, y, z in m).
/// Only lcec is involved (no peer implements this objective), so there is no ratio.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "lcec/alignment/edge_alignment.hpp"
#include "lcec/core/metrics.hpp"
#include "lcec/pipeline/calibration_options.hpp"
#include "lcec/pipeline/prior.hpp"
#include "lcec/pipeline/quality.hpp"
#include "lcec/sim/street.hpp"

namespace {

struct Case {
  std::string name;
  lcec::sim::LidarModel lidar;
  lcec::CalibrationOptions options;
};

}  // namespace

int main() {
#if !defined(NDEBUG)
  std::printf("bench_scan_patterns: NOT an optimised build, times are meaningless (use -DCMAKE_BUILD_TYPE=Release)\n");
#endif
  using lcec::sim::LidarModel;
  const std::vector<Case> cases = {
      {"64 beams, defaults", LidarModel::hdl64(), {}},
      {"32 beams, defaults", LidarModel::hdl32(), {}},
      {"32 beams, sparse_scan_options", LidarModel::hdl32(), lcec::sparse_scan_options()},
      {"16 beams, defaults", LidarModel::vlp16(), {}},
      {"16 beams, sparse_scan_options", LidarModel::vlp16(), lcec::sparse_scan_options()},
      {"rosette, defaults", LidarModel::livox_rosette(), {}},
      {"rosette, non_repetitive_scan_options", LidarModel::livox_rosette(), lcec::non_repetitive_scan_options()},
  };
  std::printf("synthetic street seed 3, 10 scenes, KITTI-like camera; edges from the truth-levelled view\n");
  std::printf("%-38s %8s %6s %9s | %-26s | %s\n", "LiDAR, options", "pts/scn", "horiz", "edges ms", "refined from the truth",
              "offset: rot x y z (deg), centre x y z (m)");
  for (const Case& c : cases) {
    lcec::sim::StreetOptions street;
    street.seed = 3;
    street.lidar = c.lidar;
    const lcec::sim::StreetSequence sequence = lcec::sim::make_street_sequence(street);
    const lcec::EdgeAlignmentOptions edge_options = lcec::edge_options_for(lcec::MountingPrior{}, c.options.edges);
    const lcec::Isometry3d T_view = lcec::levelled_edge_view(sequence.T_camera_lidar, edge_options.view_heading_step_deg);
    std::vector<lcec::EdgeFrame<double>> frames;
    std::vector<double> edge_ms;
    std::size_t points = 0, horizontal = 0;
    for (const lcec::sim::SimScene& scene : sequence.scenes) {
      const auto start = std::chrono::steady_clock::now();
      (void)lcec::lidar_edges(scene.cloud, sequence.camera, T_view, edge_options.lidar);
      edge_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
      frames.push_back(lcec::prepare_edge_frame(scene.cloud, scene.image, sequence.camera, T_view, edge_options));
      points += frames.back().size();
      for (const Eigen::Vector2d& d : frames.back().lidar.directions) horizontal += std::abs(d.x()) > std::abs(d.y());
    }
    std::nth_element(edge_ms.begin(), edge_ms.begin() + static_cast<std::ptrdiff_t>(edge_ms.size() / 2), edge_ms.end());
    lcec::EdgeAlignmentOptions local = edge_options;
    local.global_search = false;
    local.num_threads = 1;
    const lcec::EdgeAlignmentResult<double> refined = lcec::align_edges(frames, sequence.camera, sequence.T_camera_lidar, local);
    const lcec::CalibrationError<double> e = lcec::calibration_error(refined.T_camera_lidar, sequence.T_camera_lidar);
    const lcec::PoseOffset off = lcec::pose_offset(refined.T_camera_lidar, sequence.T_camera_lidar);
    std::printf("%-38s %8.0f %5.0f%% %9.2f | %6.3f deg %6.3f m %-8s | %+.2f %+.2f %+.2f  %+.3f %+.3f %+.3f\n", c.name.c_str(),
                static_cast<double>(points) / static_cast<double>(frames.size()),
                points > 0 ? 100.0 * static_cast<double>(horizontal) / static_cast<double>(points) : 0.0, edge_ms[edge_ms.size() / 2],
                e.rotation_deg, e.translation_m, refined.ok() ? "" : "(failed)", off.rotation_deg(0), off.rotation_deg(1), off.rotation_deg(2),
                off.centre_m(0), off.centre_m(1), off.centre_m(2));
    std::fflush(stdout);
  }
  return 0;
}
