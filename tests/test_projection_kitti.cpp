// Real-data test of the renderer: on the KITTI raw frames of ../shared/data, rendering at the
// ground truth puts every point where an independent projection (plain K * (R p + t)
// arithmetic and rounding written here) puts it: the index maps agree exactly.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <doctest/doctest.h>
#include <limits>
#include <string>
#include <vector>

#include "lcec/io/kitti.hpp"
#include "lcec/io/lidar_bin.hpp"
#include "lcec/projection/densify.hpp"
#include "lcec/projection/lidar_edges.hpp"
#include "lcec/projection/virtual_camera.hpp"
#include "test_data.hpp"

TEST_CASE("render on KITTI raw at the ground truth equals an independent K (R p + t) projection" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("kitti_raw_2011_09_26");
  const lcec::FrameSequence sequence = lcec::open_kitti_raw(data_path);
  REQUIRE(sequence.size() >= 1);
  const lcec::PinholeCamerad& camera = sequence.calibration.camera;
  const lcec::Isometry3d& T = sequence.calibration.T_camera_lidar;
  const Eigen::Matrix3d K = camera.K();
  const Eigen::Matrix3d R = T.linear();
  const Eigen::Vector3d t = T.translation();
  const int w = camera.width(), h = camera.height();
  lcec::Renderer<double> renderer;
  int total_mismatches = 0;
  for (std::size_t f = 0; f < sequence.size() && f < 10; ++f) {
    const std::vector<lcec::PointXYZI> cloud = lcec::read_velodyne_bin(sequence.lidar_files[f]);
    const lcec::VirtualViewd& view = renderer.render(cloud, camera, T);

    // Independent twin: q = K (R p + t), u = q0 / q2, v = q1 / q2, pixel floor(u + 0.5);
    // keep (float(z), index) minimal per pixel (the renderer's documented rule).
    std::vector<std::int32_t> index(static_cast<std::size_t>(w * h), -1);
    std::vector<float> best(static_cast<std::size_t>(w * h), std::numeric_limits<float>::infinity());
    int imaged = 0;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const double x = cloud[i].x, y = cloud[i].y, z = cloud[i].z;
      double pc[3];
      for (int r = 0; r < 3; ++r) pc[r] = R(r, 0) * x + R(r, 1) * y + R(r, 2) * z + t[r];
      if (!(pc[2] > 0.1)) continue;
      double q[3];
      for (int r = 0; r < 3; ++r) q[r] = K(r, 0) * pc[0] + K(r, 1) * pc[1] + K(r, 2) * pc[2];
      const double u = q[0] / q[2], v = q[1] / q[2];
      if (u < -0.5 || v < -0.5 || u >= w - 0.5 || v >= h - 0.5) continue;
      const int px = static_cast<int>(std::floor(u + 0.5)), py = static_cast<int>(std::floor(v + 0.5));
      ++imaged;
      const std::size_t k = static_cast<std::size_t>(py * w + px);
      const float zf = static_cast<float>(pc[2]);
      if (zf < best[k]) {
        best[k] = zf;
        index[k] = static_cast<std::int32_t>(i);
      }
    }
    int mismatches = 0;
    for (std::size_t k = 0; k < index.size(); ++k) mismatches += view.index.data()[k] != index[k] ? 1 : 0;
    const std::size_t edges = lcec::lidar_edge_points(view).size();
    MESSAGE("frame " << sequence.frame_ids[f] << ": " << cloud.size() << " points, " << view.points_imaged << " imaged, "
                     << view.pixels_filled << " pixels, depth " << view.depth_min << ".." << view.depth_max << " m, " << edges
                     << " edge points, index mismatches " << mismatches);
    CHECK(mismatches == 0);
    CHECK(view.points_imaged == imaged);
    CHECK(view.points_imaged > 10000);
    total_mismatches += mismatches;

    // Densification fills pixels and keeps every imaged pixel's own depth.
    const lcec::Image<float> dense = lcec::densify_depth(view);
    int filled = 0, changed = 0;
    for (std::size_t k = 0; k < dense.size(); ++k) {
      filled += dense.data()[k] > 0 ? 1 : 0;
      if (view.index.data()[k] >= 0) changed += dense.data()[k] != view.depth.data()[k] ? 1 : 0;
    }
    CHECK(filled > view.pixels_filled);
    CHECK(changed == 0);
  }
  CHECK(total_mismatches == 0);
}
