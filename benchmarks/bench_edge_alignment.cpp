/// The whole dense edge alignment on the 10 KITTI raw frames of ../shared/data (or
/// LCEC_DATA_DIR), from the LiDAR-origin start, time per part: LiDAR edge points (render of
/// the enlarged view, jumps, directions), image side (median, Canny, 8 oriented distance
/// transforms at 3 levels), the two grids, the LM refinement of the hypotheses. One thread,
/// then the default thread count; accuracy (e_r / e_t against the ground truth) with each.
/// Reading the files is not timed. No peer library implements this search, so there is no
/// ratio; bench_alignment_edges compares Canny and the distance transform with OpenCV.
#include <lcec/alignment/edge_alignment.hpp>
#include <lcec/io.hpp>
#include <lcec/lcec.hpp>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace {

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

int main() {
  const char* env = std::getenv("LCEC_DATA_DIR");
  const std::string drive_dir = std::string((env != nullptr && *env != '\0') ? env : LCEC_DEFAULT_DATA_DIR) + "/kitti_raw_2011_09_26";
  try {
    const lcec::FrameSequence drive = lcec::open_kitti_raw(drive_dir);
    const lcec::PinholeCamerad& camera = drive.calibration.camera;
    const lcec::Isometry3d T_start = lcec::front_facing_rotation<double>();
    std::vector<std::vector<lcec::PointXYZI>> clouds;
    std::vector<lcec::Image<lcec::Rgb8>> images;
    for (std::size_t f = 0; f < drive.size() && f < 10; ++f) {
      clouds.push_back(lcec::read_velodyne_bin(drive.lidar_files[f]));
      images.push_back(lcec::read_image_rgb(drive.image_files[f]));
    }
    std::printf("bench_edge_alignment: KITTI raw %s, %zu frames %dx%d, start %.2f deg / %.3f m from the truth\n", drive.name.c_str(),
                clouds.size(), camera.width(), camera.height(), lcec::calibration_error(T_start, drive.calibration.T_camera_lidar).rotation_deg,
                lcec::calibration_error(T_start, drive.calibration.T_camera_lidar).translation_m);
    for (const int threads : {1, 0}) {
      lcec::EdgeAlignmentOptions options;
      options.num_threads = threads;
      std::vector<lcec::EdgeFrame<double>> frames(clouds.size());
      double t_lidar = 0, t_image = 0;
      std::size_t points = 0;
      for (std::size_t f = 0; f < clouds.size(); ++f) {
        auto start = std::chrono::steady_clock::now();
        frames[f].lidar = lcec::lidar_edges(clouds[f], camera, T_start, options.lidar);
        for (const auto& d : frames[f].lidar.directions) frames[f].bins.push_back(lcec::orientation_bin(d, options.canny.orientation_bins));
        t_lidar += seconds_since(start);
        start = std::chrono::steady_clock::now();
        frames[f].image = lcec::image_edge_pyramid(lcec::to_grey(images[f]), options);
        t_image += seconds_since(start);
        points += frames[f].size();
      }
      if (threads == 0) {
        // The same preparation through prepare_edge_frames: frames in parallel.
        const auto start = std::chrono::steady_clock::now();
        const auto parallel = lcec::prepare_edge_frames(clouds, images, camera, T_start, options);
        std::printf("  prepare_edge_frames over %zu frames, default threads: %.3f s\n", parallel.size(), seconds_since(start));
      }
      const auto result = lcec::align_edges(frames, camera, T_start, options);
      const auto error = lcec::calibration_error(result.T_camera_lidar, drive.calibration.T_camera_lidar);
      std::printf("  threads %-7s LiDAR edges %6.3f s | image edges + DTs %6.3f s | grids %6.3f s | LM %6.3f s | total %6.3f s"
                  " | %zu points, %zu hypotheses, e_r %.3f deg, e_t %.3f m%s\n",
                  threads == 0 ? "default" : "1", t_lidar, t_image, result.seconds_grids, result.seconds_refinement,
                  t_lidar + t_image + result.seconds_grids + result.seconds_refinement, points, result.hypotheses.size(), error.rotation_deg,
                  error.translation_m, result.ok() ? "" : (" (" + result.reason + ")").c_str());
    }
    return 0;
  } catch (const lcec::Error& e) {
    std::printf("bench_edge_alignment: skipped, no KITTI raw data (%s)\n", e.what());
    return 0;
  }
}
