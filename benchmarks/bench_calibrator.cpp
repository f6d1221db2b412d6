/// The whole calibration (lcec::Calibrator with its defaults) on every set it can find:
/// the built-in synthetic street sequence with 64, 32 and 16 beams (10 scenes), and, with
/// ../shared/data (or LCEC_DATA_DIR), KITTI raw (10 frames), KITTI-360 (10 frames), KITTI
/// object 000001, nuScenes CAM_FRONT and PJLab scene_auto. Each set runs with no initial guess
/// and from a guess 2 deg / 0.2 m off the truth (a seeded random axis and direction), and
/// prints e_r / e_t, the status and the wall time per stage. `--threads N` (default 0 = all
/// cores), `--only NAME` (a substring of the set's name). No peer library calibrates
/// target-free from scratch, so there is no ratio here.
#include <lcec/lcec.hpp>
#include <lcec/pipeline/calibrator.hpp>
#include <lcec/sim/street.hpp>
#ifdef LCEC_BENCH_HAVE_IO
#include <lcec/io.hpp>

#include <filesystem>
#endif

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace {

struct Set {
  std::string name;
  lcec::PinholeCamerad camera;
  lcec::Isometry3d T_true = lcec::Isometry3d::Identity();
  std::vector<std::vector<lcec::PointXYZI>> clouds;
  std::vector<lcec::Image<lcec::Rgb8>> images;
};

void run(const Set& set, int threads, const std::optional<lcec::Isometry3d>& guess, const char* start) {
  lcec::CalibrationOptions options;
  options.num_threads = threads;
  lcec::Calibrator<double> calibrator(set.camera, options);
  for (std::size_t t = 0; t < set.clouds.size(); ++t) {
    if (guess) {
      calibrator.add_scene(set.clouds[t], set.images[t], *guess);
    } else {
      calibrator.add_scene(set.clouds[t], set.images[t]);
    }
  }
  const lcec::CalibrationResult<double> result = calibrator.solve();
  const lcec::CalibrationError e0 = lcec::calibration_error(result.T_start, set.T_true);
  const lcec::CalibrationError ec = lcec::calibration_error(result.T_coarse, set.T_true);
  const lcec::CalibrationError e = lcec::calibration_error(result.T_camera_lidar, set.T_true);
  const lcec::StageTimings& s = result.timings;
  std::printf("%-22s %-9s %5.2f/%5.3f | %5.3f/%5.3f | %6.3f/%6.3f %-14s | %5.2f %5.2f %5.2f %5.2f %5.2f | %6.2f\n", set.name.c_str(), start,
              e0.rotation_deg, e0.translation_m, ec.rotation_deg, ec.translation_m, e.rotation_deg, e.translation_m,
              lcec::to_string(result.status), s.discriminator, s.edge_preparation, s.coarse_alignment, s.matching, s.pose, s.total);
  if (!result.ok()) std::printf("%-22s   reason: %s\n", "", result.reason.c_str());
}

Set synthetic(int beams) {
  lcec::sim::StreetOptions options;
  options.scenes = 10;
  options.lidar = lcec::sim::LidarModel::with_beams(beams);
  const lcec::sim::StreetSequence sequence = lcec::sim::make_street_sequence(options);
  Set set;
  set.name = "synthetic " + std::to_string(beams) + " beams";
  set.camera = sequence.camera;
  set.T_true = sequence.T_camera_lidar;
  for (const auto& scene : sequence.scenes) {
    set.clouds.push_back(scene.cloud);
    set.images.push_back(scene.image);
  }
  return set;
}

#ifdef LCEC_BENCH_HAVE_IO
std::optional<Set> kitti_sequence(const std::string& name, const lcec::FrameSequence& sequence) {
  Set set;
  set.name = name;
  set.camera = sequence.calibration.camera;
  set.T_true = sequence.calibration.T_camera_lidar;
  for (std::size_t f = 0; f < sequence.size() && f < 10; ++f) {
    set.clouds.push_back(lcec::read_velodyne_bin(sequence.lidar_files[f]));
    set.images.push_back(lcec::read_image_rgb(sequence.image_files[f]));
  }
  return set;
}
#endif

}  // namespace

int main(int argc, char** argv) {
  int threads = 0;
  std::string only;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--threads") == 0 && i + 1 < argc) {
      threads = std::atoi(argv[++i]);
    } else if (std::strcmp(argv[i], "--only") == 0 && i + 1 < argc) {
      only = argv[++i];
    } else {
      std::fprintf(stderr, "usage: bench_calibrator [--threads N] [--only NAME]\n");
      return 2;
    }
  }
  std::vector<std::function<std::optional<Set>()>> loaders;
  for (const int beams : {64, 32, 16}) loaders.push_back([beams] { return std::optional<Set>(synthetic(beams)); });
#ifdef LCEC_BENCH_HAVE_IO
  const char* env = std::getenv("LCEC_DATA_DIR");
  const std::filesystem::path root((env != nullptr && *env != '\0') ? env : LCEC_DEFAULT_DATA_DIR);
  const auto exists = [](const std::filesystem::path& p) {
    std::error_code ec;
    return std::filesystem::exists(p, ec);
  };
  loaders.push_back([&]() -> std::optional<Set> {
    if (!exists(root / "kitti_raw_2011_09_26")) return std::nullopt;
    return kitti_sequence("KITTI raw 10 frames", lcec::open_kitti_raw((root / "kitti_raw_2011_09_26").string()));
  });
  loaders.push_back([&]() -> std::optional<Set> {
    if (!exists(root / "kitti360_2013_05_28")) return std::nullopt;
    return kitti_sequence("KITTI-360 10 frames", lcec::open_kitti360((root / "kitti360_2013_05_28").string()));
  });
  loaders.push_back([&]() -> std::optional<Set> {
    const std::filesystem::path dir = root / "kitti_object" / "training";
    if (!exists(dir)) return std::nullopt;
    Set set;
    set.name = "KITTI object 000001";
    set.images.push_back(lcec::read_image_rgb((dir / "image_2" / "000001.png").string()));
    const auto calibration =
        lcec::read_kitti_object_calibration((dir / "calib" / "000001.txt").string(), set.images[0].width(), set.images[0].height());
    set.camera = calibration.camera;
    set.T_true = calibration.T_camera_lidar;
    set.clouds.push_back(lcec::read_velodyne_bin((dir / "velodyne" / "000001.bin").string()));
    return set;
  });
  loaders.push_back([&]() -> std::optional<Set> {
    const std::filesystem::path json = root / "nuscenes_mini_sample" / "calibration.json";
    if (!exists(json)) return std::nullopt;
    const lcec::NuScenesSample sample = lcec::read_nuscenes_sample(json.string());
    const lcec::NuScenesCamera& front = sample.camera("CAM_FRONT");
    Set set;
    set.name = "nuScenes CAM_FRONT";
    set.camera = front.calibration.camera;
    set.T_true = front.calibration.T_camera_lidar;
    set.clouds.push_back(lcec::read_nuscenes_bin(sample.lidar_file));
    set.images.push_back(lcec::read_image_rgb(front.image_file));
    return set;
  });
  loaders.push_back([&]() -> std::optional<Set> {
    const std::filesystem::path dir = root / "pjlab_opencalib" / "scene_auto";
    if (!exists(dir)) return std::nullopt;
    Set set;
    set.name = "PJLab scene_auto";
    set.images.push_back(lcec::read_image_rgb((dir / "calib.png").string()));
    set.camera = lcec::read_opencalib_intrinsics((dir / "center_camera-intrinsic.json").string(), set.images[0].width(), set.images[0].height());
    set.T_true = lcec::read_opencalib_extrinsics((dir / "top_center_lidar-to-center_camera-extrinsic.json").string());
    set.clouds.push_back(lcec::read_pcd((dir / "calib.pcd").string()));
    return set;
  });
#endif
  std::printf("bench_calibrator: threads %d (0 = all); errors e_r deg / e_t m; stage times in s\n", threads);
  std::printf("%-22s %-9s %-11s | %-11s | %-13s %-14s | %5s %5s %5s %5s %5s | %6s\n", "set", "start", "start err", "coarse", "final", "status",
              "disc", "edges", "align", "match", "pose", "total");
  try {
    for (const auto& load : loaders) {
      const std::optional<Set> set = load();
      if (!set) continue;
      if (!only.empty() && set->name.find(only) == std::string::npos) continue;
      run(*set, threads, std::nullopt, "no guess");
      lcec::Random random(7);
      run(*set, threads, lcec::perturbed_pose(set->T_true, 2.0, 0.2, random), "2deg/.2m");
    }
  } catch (const lcec::Error& e) {
    std::fprintf(stderr, "bench_calibrator: %s\n", e.what());
    return 1;
  }
  return 0;
}
