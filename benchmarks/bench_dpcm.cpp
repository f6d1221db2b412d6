/// DPCM stage by stage on a real KITTI raw frame (the first of ../shared/data's drive, or
/// LCEC_DATA_DIR), textural pathway, one virtual view at the ground truth:
///   camera side  = segment the RGB image, polygon corners + Shi–Tomasi, patches (once per image)
///   virtual side = render LIP/LDP, densify, segment, polygon corners, trace to LiDAR points
///   masks        = C3M cost matrix + mutual minima + box similarities
///   match        = match_sides: masks + Eq. (6) candidates (k-d tree) + mutual minima
/// Median of 7 runs each, with the accuracy of the result (correspondences within 3 px of the
/// projection of their LiDAR point under the ground truth). No peer library implements DPCM,
/// so there is no ratio here; bench_matching compares the k-d tree path with brute force.
#include <lcec/io.hpp>
#include <lcec/matching/dpcm.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench_timing.hpp"

namespace {

using lcec::bench::median_ms;

}  // namespace

int main() {
  const char* env = std::getenv("LCEC_DATA_DIR");
  const std::string drive_dir = std::string((env != nullptr && *env != '\0') ? env : LCEC_DEFAULT_DATA_DIR) + "/kitti_raw_2011_09_26";
  try {
    const lcec::FrameSequence drive = lcec::open_kitti_raw(drive_dir);
    const auto cloud = lcec::read_velodyne_bin(drive.lidar_files.front());
    const auto image = lcec::read_image_rgb(drive.image_files.front());
    const lcec::PinholeCamerad& camera = drive.calibration.camera;
    const lcec::Isometry3d& T_true = drive.calibration.T_camera_lidar;
    const lcec::GraphSegmenter segmenter;
    const lcec::DpcmOptions options;
    const lcec::Image<float> grey = lcec::to_grey(image);
    const lcec::Image<float> rgb = lcec::to_float(image);
    constexpr int kRepeats = 7;

    lcec::CameraSide camera_side;
    const double t_camera = median_ms(kRepeats, [&] { camera_side = lcec::prepare_camera_side(lcec::Pathway::textural, rgb, grey, segmenter, options); });
    lcec::VirtualSide<double> virtual_side;
    const double t_virtual = median_ms(kRepeats, [&] {
      virtual_side = lcec::prepare_virtual_side(cloud, camera, lcec::Pathway::textural, T_true, segmenter, options);
    });
    std::vector<lcec::MaskPair> pairs;
    const double t_masks = median_ms(kRepeats, [&] { pairs = lcec::match_masks(virtual_side.masks, camera_side.masks, options.masks); });
    std::vector<lcec::Correspondence<double>> found;
    const double t_match = median_ms(kRepeats, [&] {
      found.clear();
      lcec::match_sides(virtual_side, camera_side, options, 0, found);
    });
    int correct = 0;
    for (const auto& c : found) {
      Eigen::Vector2d uv;
      correct += camera.project(T_true * c.point_lidar, uv) && (uv - c.pixel).norm() < 3.0 ? 1 : 0;
    }
    std::printf("bench_dpcm: KITTI raw %s frame %s, %zu points, %dx%d, textural pathway, view at the ground truth\n", drive.name.c_str(),
                drive.frame_ids.front().c_str(), cloud.size(), camera.width(), camera.height());
    std::printf("  camera side   %8.1f ms  (%zu masks, %d polygon + %zu Shi-Tomasi corners)\n", t_camera, camera_side.masks.size(),
                camera_side.polygon_corners, camera_side.corners.size() - static_cast<std::size_t>(camera_side.polygon_corners));
    std::printf("  virtual side  %8.1f ms  (%zu masks, %zu traced of %d polygon corners)\n", t_virtual, virtual_side.masks.size(),
                virtual_side.corners.size(), virtual_side.polygon_corners);
    std::printf("  mask matching %8.3f ms  (%zu pairs)\n", t_masks, pairs.size());
    std::printf("  match_sides   %8.3f ms  (%zu correspondences, %.1f %% within 3 px under the ground truth)\n", t_match, found.size(),
                found.empty() ? 0.0 : 100.0 * correct / static_cast<double>(found.size()));
    return 0;
  } catch (const lcec::Error& e) {
    std::printf("bench_dpcm: skipped, no KITTI raw data (%s)\n", e.what());
    return 0;
  }
}
