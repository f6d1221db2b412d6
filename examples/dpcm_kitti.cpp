// DPCM on real KITTI raw frames: how many 3D–2D correspondences the textural pathway finds,
// and how many are correct (the LiDAR point projects within 3 px of its camera corner under
// the ground truth), with the virtual camera at the ground truth and at 1, 3 and 10 px of
// misregistration (a rotation about a fixed random axis by atan(n / fx)). Then the joint
// PnP of all frames' correspondences at each misregistration.
//
//   lcec_dpcm_kitti [--kitti-raw DIR] [--frames N] [--threshold PX] [--paper-cost]
//
// The defaults of DpcmOptions were chosen on frames 0, 8, 16 and 24 of the shared drive
// (marked * below); the others are held out. --paper-cost uses Eq. (6) with the
// paper's weights (CornerMatchOptions{}) instead.
#include <lcec/io.hpp>
#include <lcec/lcec.hpp>
#include <lcec/matching/dpcm.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

namespace {

int usage(const std::string& problem) {
  std::cerr << "lcec_dpcm_kitti: " << problem << "\n"
            << "usage: lcec_dpcm_kitti [--kitti-raw DIR] [--frames N] [--threshold PX] [--paper-cost]\n";
  return 2;
}

double reprojection_px(const lcec::PinholeCamerad& camera, const lcec::Isometry3d& T_camera_lidar, const lcec::Correspondence<double>& c) {
  Eigen::Vector2d uv;
  if (!camera.project(T_camera_lidar * c.point_lidar, uv)) return std::numeric_limits<double>::infinity();
  return (uv - c.pixel).norm();
}

}  // namespace

int main(int argc, char** argv) {
  const char* env = std::getenv("LCEC_DATA_DIR");
  std::string drive_dir = std::string((env != nullptr && *env != '\0') ? env : LCEC_DEFAULT_DATA_DIR) + "/kitti_raw_2011_09_26";
  std::size_t max_frames = 10;
  double threshold_px = 3.0;
  bool paper_cost = false;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--paper-cost") {
      paper_cost = true;
      continue;
    }
    if (i + 1 >= argc) return usage("missing value after " + flag);
    const std::string value = argv[++i];
    try {
      if (flag == "--kitti-raw") {
        drive_dir = value;
      } else if (flag == "--frames") {
        max_frames = static_cast<std::size_t>(std::stoul(value));
      } else if (flag == "--threshold") {
        threshold_px = std::stod(value);
      } else {
        return usage("unknown argument '" + flag + "'");
      }
    } catch (const std::logic_error&) {
      return usage("bad value '" + value + "' for " + flag);
    }
  }
  try {
    const lcec::FrameSequence drive = lcec::open_kitti_raw(drive_dir);
    const lcec::PinholeCamerad& camera = drive.calibration.camera;
    const lcec::Isometry3d& T_true = drive.calibration.T_camera_lidar;
    const std::vector<double> misregistration_px = {0, 1, 3, 10};
    const Eigen::Vector3d axis = Eigen::Vector3d(0.3, -0.8, 0.5).normalized();
    const lcec::GraphSegmenter segmenter;
    lcec::DpcmOptions options;
    if (paper_cost) options.corners = lcec::CornerMatchOptions{};

    std::vector<std::vector<lcec::SceneCorrespondences<double>>> scenes(misregistration_px.size());
    // [0]: all frames, [1]: the frames the defaults were tuned on, [2]: the held-out frames.
    std::vector<std::vector<int>> total(3, std::vector<int>(misregistration_px.size(), 0)), correct = total;
    const auto tuned_on = [](std::size_t frame) { return frame < 8 && frame % 2 == 0; };
    std::printf("%-12s %6s  %s\n", "frame", "points", "correspondences (correct < 3 px) at 0 / 1 / 3 / 10 px");
    const auto start = std::chrono::steady_clock::now();
    for (std::size_t f = 0; f < std::min(max_frames, drive.size()); ++f) {
      const auto cloud = lcec::read_velodyne_bin(drive.lidar_files[f]);
      const auto image = lcec::read_image_rgb(drive.image_files[f]);
      std::printf("%-11s%s %6zu ", drive.frame_ids[f].c_str(), tuned_on(f) ? "*" : " ", cloud.size());
      for (std::size_t m = 0; m < misregistration_px.size(); ++m) {
        const double angle = std::atan(misregistration_px[m] / camera.fx());
        const lcec::Isometry3d T_view = lcec::Isometry3d(Eigen::AngleAxisd(angle, axis)) * T_true;
        const auto result = lcec::dual_path_matching(cloud, image, camera, {T_view}, {}, segmenter, lcec::NoDepthEstimator{}, options);
        int good = 0;
        for (const auto& c : result.correspondences) good += reprojection_px(camera, T_true, c) < threshold_px ? 1 : 0;
        const int n = static_cast<int>(result.correspondences.size());
        for (const std::size_t set : {std::size_t{0}, tuned_on(f) ? std::size_t{1} : std::size_t{2}}) {
          total[set][m] += n;
          correct[set][m] += good;
        }
        scenes[m].push_back(result.scene_correspondences());
        std::printf(" %4d (%3.0f %%)", n, n > 0 ? 100.0 * good / n : 0.0);
      }
      std::printf("\n");
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const char* names[3] = {"all frames", "tuned on (*)", "held out"};
    for (std::size_t set = 0; set < 3; ++set) {
      std::printf("%-19s", names[set]);
      for (std::size_t m = 0; m < misregistration_px.size(); ++m) {
        const int n = total[set][m];
        std::printf(" %4d (%3.0f %%)", n, n > 0 ? 100.0 * correct[set][m] / n : 0.0);
      }
      std::printf("\n");
    }
    std::printf("DPCM time: %.2f s for %zu runs (%.0f ms per view, segmentation included)\n\n", seconds,
                4 * std::min(max_frames, drive.size()), 1000.0 * seconds / static_cast<double>(4 * std::min(max_frames, drive.size())));

    std::printf("joint multi-scene PnP of all frames' correspondences:\n");
    for (std::size_t m = 0; m < misregistration_px.size(); ++m) {
      const lcec::Isometry3d T_view = lcec::Isometry3d(Eigen::AngleAxisd(std::atan(misregistration_px[m] / camera.fx()), axis)) * T_true;
      const auto start_error = lcec::calibration_error(T_view, T_true);
      const auto solved = lcec::solve_multi_scene(scenes[m], camera);
      if (!solved.ok()) {
        std::printf("  %4.0f px start (%.3f deg): failed: %s\n", misregistration_px[m], start_error.rotation_deg, solved.reason.c_str());
        continue;
      }
      const auto error = lcec::calibration_error(solved.T_camera_lidar, T_true);
      std::printf("  %4.0f px start (%.3f deg): e_r %.3f deg, e_t %.3f m\n", misregistration_px[m], start_error.rotation_deg,
                  error.rotation_deg, error.translation_m);
    }
    return 0;
  } catch (const lcec::Error& e) {
    std::cerr << e.what() << '\n';
    return 1;
  }
}
