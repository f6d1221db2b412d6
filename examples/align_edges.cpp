// Dense edge alignment (ARCHITECTURE.md "Dense edge alignment") on the real data sets of
// ../shared/data: how well align_edges() finds the extrinsic of KITTI raw and KITTI-360
// from several frames jointly, and where the objective's minimum sits on single frames.
//
//   lcec_align_edges [--data DIR] [--kitti-raw DIR] [--kitti360 DIR] [--only kitti-raw|kitti360]
//                    [--frames LIST] [--starts N] [--seed S] [--threads N] [--scan]
//                    [--far-range M] [--min-linearity X] [--min-points N] [--median K] [--gap PX]
//
// Sequences (default): per sequence and frame count (--frames, default 10,5,3; evenly spread
// frames), with the LiDAR edges extracted once per scan from the front-facing LiDAR-origin
// view:
//  - no-guess: align_edges from front_facing_rotation (the LiDAR-origin pose);
//  - bias: refinement only (global_search = false) from the ground truth: where it ends;
//  - per start level (2 deg / 0.2 m, 5 deg / 0.5 m, 10 deg / 1 m), N random starts (a
//    rotation by exactly the angle about a uniformly random axis, applied on the left; the
//    camera centre moved by exactly the distance in a uniformly random direction):
//    successes (e_r < 0.5 deg and e_t < 0.1 m), median e_r / e_t, mean time per run.
// The random starts of a level are the same for every frame count of a sequence.
//
// --scan (single frames): KITTI object 000001, nuScenes CAM_FRONT, PJLab scene_auto
// (distorted camera) and the first frame of each sequence: refinement from the truth, and
// detail::edge_cost (level 0, tau = selection_tau_px) along each of the 6 axes around the
// truth (left rotations about the camera x, y, z axes +-2 deg in 0.1 deg steps; camera-centre
// offsets along the camera x, y, z axes +-0.3 m in 0.02 m steps): the offset of the minimum.
//
// The option flags override EdgeAlignmentOptions for objective experiments: --far-range
// (far_range_m), --min-linearity / --min-points (lidar.min_linearity / min_points),
// --median (canny.median_size: 0, 3 or 5), --gap (lidar.jumps.max_horizontal_gap_px: the
// default 2 px suits KITTI's HDL-64E at fx ~720; nuScenes and PJLab put neighbouring points of
// a ring ~7 px apart and find no edge points at all without ~8). Exit codes: 0 ok, 1 unreadable data, 2 bad
// arguments. A data set that is not there is skipped with a message.
#include <lcec/alignment/edge_alignment.hpp>
#include <lcec/io.hpp>
#include <lcec/lcec.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

const char* const kUsage =
    "usage: lcec_align_edges [--data DIR] [--kitti-raw DIR] [--kitti360 DIR] [--only kitti-raw|kitti360]\n"
    "                        [--frames LIST] [--starts N] [--seed S] [--threads N] [--scan]\n"
    "                        [--far-range M] [--min-linearity X] [--min-points N] [--median K] [--gap PX]\n";

int usage(const std::string& problem) {
  std::cerr << "lcec_align_edges: " << problem << "\n" << kUsage;
  return 2;
}

/// Thrown by the argument parsers; main turns it into the usage message and exit code 2.
struct BadArgument : std::runtime_error {
  using std::runtime_error::runtime_error;
};

double parse_double(const std::string& flag, const std::string& value) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(value, &used);
  } catch (const std::logic_error&) {
    used = 0;
  }
  if (used == 0 || used != value.size() || !std::isfinite(v)) throw BadArgument("bad value '" + value + "' for " + flag);
  return v;
}

long long parse_integer(const std::string& flag, const std::string& value, long long lo, long long hi) {
  std::size_t used = 0;
  long long v = 0;
  try {
    v = std::stoll(value, &used);
  } catch (const std::logic_error&) {
    used = 0;
  }
  if (used == 0 || used != value.size()) throw BadArgument("bad value '" + value + "' for " + flag);
  if (v < lo || v > hi) {
    throw BadArgument("value " + value + " for " + flag + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return v;
}

std::vector<int> parse_frame_list(const std::string& flag, const std::string& value) {
  std::vector<int> counts;
  std::size_t begin = 0;
  while (begin <= value.size()) {
    const std::size_t comma = value.find(',', begin);
    const std::string item = value.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin);
    counts.push_back(static_cast<int>(parse_integer(flag, item, 1, 10000)));
    if (comma == std::string::npos) break;
    begin = comma + 1;
  }
  return counts;
}

struct Settings {
  std::string data_dir;
  std::string kitti_raw_dir, kitti360_dir;  // empty: data_dir / default name
  std::string only;                         // empty, "kitti-raw" or "kitti360"
  std::vector<int> frame_counts{10, 5, 3};
  int starts = 20;
  std::uint64_t seed = 0;
  bool scan = false;
  lcec::EdgeAlignmentOptions options;
};

struct Level {
  double angle_deg, distance_m;
};
const std::vector<Level> kLevels = {{2.0, 0.2}, {5.0, 0.5}, {10.0, 1.0}};

bool succeeded(const lcec::CalibrationError<double>& e) { return e.rotation_deg < 0.5 && e.translation_m < 0.1; }

double median(std::vector<double> v) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t mid = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid), v.end());
  const double upper = v[mid];
  if (v.size() % 2 == 1) return upper;
  return 0.5 * (upper + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(mid)));
}

/// Indices of `count` frames evenly spread over `size` (all when count >= size).
std::vector<std::size_t> spread(std::size_t size, std::size_t count) {
  std::vector<std::size_t> out;
  if (count >= size) {
    for (std::size_t i = 0; i < size; ++i) out.push_back(i);
  } else if (count == 1) {
    out.push_back(0);
  } else {
    for (std::size_t k = 0; k < count; ++k) {
      out.push_back(static_cast<std::size_t>(std::floor(static_cast<double>(k) * static_cast<double>(size - 1) / static_cast<double>(count - 1) + 0.5)));
    }
  }
  return out;
}

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

struct Timed {
  lcec::EdgeAlignmentResult<double> result;
  double seconds = 0;
};

Timed timed_align(const std::vector<lcec::EdgeFrame<double>>& frames, const lcec::PinholeCamerad& camera, const lcec::Isometry3d& T_start,
                  const lcec::EdgeAlignmentOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  Timed t;
  t.result = lcec::align_edges(frames, camera, T_start, options);
  t.seconds = seconds_since(start);
  return t;
}

std::string er_et(const lcec::CalibrationError<double>& e) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%5.2f/%5.3f", e.rotation_deg, e.translation_m);
  return buffer;
}

// ---------------------------------------------------------------- sequences

struct SequenceSpec {
  std::string key;  // "kitti-raw" / "kitti360"
  std::string dir;
};

lcec::FrameSequence open_sequence(const SequenceSpec& spec) {
  return spec.key == "kitti-raw" ? lcec::open_kitti_raw(spec.dir) : lcec::open_kitti360(spec.dir);
}

void run_sequence(const SequenceSpec& spec, const Settings& settings) {
  const lcec::FrameSequence sequence = open_sequence(spec);
  const lcec::PinholeCamerad& camera = sequence.calibration.camera;
  const lcec::Isometry3d& T_true = sequence.calibration.T_camera_lidar;
  const lcec::Isometry3d T_origin = lcec::front_facing_rotation<double>();
  const auto origin_error = lcec::calibration_error(T_origin, T_true);
  std::printf("\n== %s (%s): %zu frames, %dx%d; the LiDAR-origin start is %.2f deg / %.3f m off\n", spec.key.c_str(), sequence.name.c_str(),
              sequence.size(), camera.width(), camera.height(), origin_error.rotation_deg, origin_error.translation_m);

  // The frames every count needs, prepared once.
  std::vector<std::vector<std::size_t>> subsets;
  std::set<std::size_t> needed;
  for (const int count : settings.frame_counts) {
    subsets.push_back(spread(sequence.size(), static_cast<std::size_t>(count)));
    needed.insert(subsets.back().begin(), subsets.back().end());
  }
  std::map<std::size_t, lcec::EdgeFrame<double>> prepared;
  const auto t_prepare = std::chrono::steady_clock::now();
  for (const std::size_t f : needed) {
    const auto cloud = lcec::read_velodyne_bin(sequence.lidar_files[f]);
    const auto image = lcec::read_image_rgb(sequence.image_files[f]);
    prepared.emplace(f, lcec::prepare_edge_frame(cloud, image, camera, T_origin, settings.options));
  }
  std::printf("prepared %zu frames in %.2f s; edge points per frame:", prepared.size(), seconds_since(t_prepare));
  for (const auto& [f, frame] : prepared) std::printf(" %s:%zu/%zu", sequence.frame_ids[f].c_str(), frame.size(), frame.lidar.detected);
  std::printf(" (kept/detected)\n");

  // The random starts, the same for every frame count.
  lcec::Random random(settings.seed);
  std::vector<std::vector<lcec::Isometry3d>> starts(kLevels.size());
  for (std::size_t l = 0; l < kLevels.size(); ++l) {
    for (int s = 0; s < settings.starts; ++s) starts[l].push_back(lcec::perturbed_pose(T_true, kLevels[l].angle_deg, kLevels[l].distance_m, random));
  }

  lcec::EdgeAlignmentOptions local = settings.options;
  local.global_search = false;

  struct Row {
    std::size_t frames = 0;
    int points = 0;
    lcec::CalibrationError<double> no_guess, bias;
    double no_guess_s = 0;
    std::vector<int> success;
    std::vector<double> median_er, median_et, mean_s;
  };
  std::vector<Row> rows;
  for (const std::vector<std::size_t>& subset : subsets) {
    std::vector<lcec::EdgeFrame<double>> frames;
    for (const std::size_t f : subset) frames.push_back(prepared.at(f));
    Row row;
    row.frames = frames.size();
    for (const auto& frame : frames) row.points += static_cast<int>(frame.size());

    const Timed no_guess = timed_align(frames, camera, T_origin, settings.options);
    row.no_guess = lcec::calibration_error(no_guess.result.T_camera_lidar, T_true);
    row.no_guess_s = no_guess.seconds;
    if (!no_guess.result.ok()) std::printf("  %zu frames, no-guess: %s\n", row.frames, no_guess.result.reason.c_str());
    const Timed bias = timed_align(frames, camera, T_true, local);
    row.bias = lcec::calibration_error(bias.result.T_camera_lidar, T_true);

    for (std::size_t l = 0; l < kLevels.size(); ++l) {
      int ok = 0;
      double total_s = 0;
      std::vector<double> er, et;
      for (const lcec::Isometry3d& T_start : starts[l]) {
        const Timed run = timed_align(frames, camera, T_start, settings.options);
        const auto e = lcec::calibration_error(run.result.T_camera_lidar, T_true);
        ok += succeeded(e) ? 1 : 0;
        er.push_back(e.rotation_deg);
        et.push_back(e.translation_m);
        total_s += run.seconds;
      }
      row.success.push_back(ok);
      row.median_er.push_back(median(er));
      row.median_et.push_back(median(et));
      row.mean_s.push_back(starts[l].empty() ? 0.0 : total_s / static_cast<double>(starts[l].size()));
    }
    rows.push_back(row);
    std::fflush(stdout);
  }

  std::printf("%-6s %5s | %-11s %6s | %-11s", "frames", "pts", "no-guess", "time", "bias");
  for (const Level& level : kLevels) {
    char head[40];
    std::snprintf(head, sizeof head, "%g deg/%g m", level.angle_deg, level.distance_m);
    std::printf(" | %-25s", head);
  }
  std::printf("\n%-6s %5s | %-11s %6s | %-11s", "", "", "e_r/e_t", "s", "e_r/e_t");
  for (std::size_t l = 0; l < kLevels.size(); ++l) std::printf(" | %-25s", "ok  med e_r/e_t   s/run");
  std::printf("\n");
  for (const Row& row : rows) {
    std::printf("%-6zu %5d | %s %6.2f | %s", row.frames, row.points, er_et(row.no_guess).c_str(), row.no_guess_s, er_et(row.bias).c_str());
    for (std::size_t l = 0; l < kLevels.size(); ++l) {
      char ok[16];
      std::snprintf(ok, sizeof ok, "%d/%d", row.success[l], settings.starts);
      if (settings.starts == 0) {
        std::printf(" | %-25s", "-");
      } else {
        std::printf(" | %-5s %5.2f/%5.3f %6.2f", ok, row.median_er[l], row.median_et[l], row.mean_s[l]);
      }
    }
    std::printf("\n");
  }
  std::printf("(e_r deg / e_t m; success: e_r < 0.5 deg and e_t < 0.1 m; %d starts per level, seed %llu)\n", settings.starts,
              static_cast<unsigned long long>(settings.seed));
}

// ---------------------------------------------------------------- single frames

struct SingleFrame {
  std::string name;
  lcec::PinholeCamerad camera;
  lcec::Isometry3d T_true = lcec::Isometry3d::Identity();
  std::vector<lcec::PointXYZI> cloud;
  lcec::Image<lcec::Rgb8> image;
};

/// The view the LiDAR edges are extracted from: front_facing_rotation when the camera looks
/// roughly along LiDAR +x (within 30 deg), else the truth's rotation at the LiDAR origin.
lcec::Isometry3d edge_view(const lcec::Isometry3d& T_true, bool& front_facing) {
  const Eigen::Vector3d optical_axis = T_true.linear().row(2).transpose();  // camera z in LiDAR coordinates
  front_facing = optical_axis.x() > std::cos(30.0 * kDeg);
  if (front_facing) return lcec::front_facing_rotation<double>();
  lcec::Isometry3d T = lcec::Isometry3d::Identity();
  T.linear() = T_true.linear();
  return T;
}

/// Prints the frame's row; returns where the refinement from the truth ended (none when it could not run).
std::optional<lcec::Isometry3d> scan_frame(const SingleFrame& single, const Settings& settings) {
  bool front_facing = true;
  const lcec::Isometry3d T_view = edge_view(single.T_true, front_facing);
  const std::vector<lcec::EdgeFrame<double>> frames = {lcec::prepare_edge_frame(single.cloud, single.image, single.camera, T_view, settings.options)};
  lcec::EdgeAlignmentOptions local = settings.options;
  local.global_search = false;
  const Timed refined = timed_align(frames, single.camera, single.T_true, local);
  if (!refined.result.ok()) {
    std::printf("%-26s %4zu/%-5zu %-5s | not aligned: %s\n", single.name.c_str(), frames[0].size(), frames[0].lidar.detected,
                front_facing ? "front" : "truth", refined.result.reason.c_str());
    return std::nullopt;
  }
  const auto e = lcec::calibration_error(refined.result.T_camera_lidar, single.T_true);
  const double tau = settings.options.selection_tau_px;
  const double cost_truth = lcec::detail::edge_cost(frames, single.camera, single.T_true, 0, tau, 1);

  // Cost along the 6 axes: left rotations about camera axes, camera-centre offsets along camera axes.
  std::printf("%-26s %4zu/%-5zu %-5s | %s %7.4f %7.4f", single.name.c_str(), frames[0].size(), frames[0].lidar.detected,
              front_facing ? "front" : "truth", er_et(e).c_str(), cost_truth, refined.result.cost);
  for (int axis = 0; axis < 6; ++axis) {
    const bool rotation = axis < 3;
    const int steps = rotation ? 20 : 15;
    const double step = rotation ? 0.1 : 0.02;
    double best_offset = 0, best_cost = std::numeric_limits<double>::infinity();
    for (int k = -steps; k <= steps; ++k) {
      const double offset = k * step;
      lcec::Isometry3d T = single.T_true;
      if (rotation) {
        T = lcec::Isometry3d(Eigen::AngleAxisd(offset * kDeg, Eigen::Vector3d::Unit(axis))) * single.T_true;
      } else {
        // Camera centre moved by `offset` along camera axis (axis - 3): t' = t - offset e.
        T.translation() -= offset * Eigen::Vector3d::Unit(axis - 3);
      }
      const double cost = lcec::detail::edge_cost(frames, single.camera, T, 0, tau, 1);
      if (cost < best_cost) {
        best_cost = cost;
        best_offset = offset;
      }
    }
    std::printf(rotation ? " %+5.1f" : " %+6.2f", best_offset);
  }
  std::printf("\n");
  std::fflush(stdout);
  return refined.result.T_camera_lidar;
}

void print_scan_header(double tau) {
  std::printf("\n== single frames: refinement from the truth and the cost (level 0, tau %.1f px) along 6 axes around it\n", tau);
  std::printf("%-26s %-10s %-5s | %-11s %7s %7s | %-23s | %s\n", "frame", "pts/det", "view", "refined", "c@truth", "c@ref",
              "argmin rot x y z (deg)", "argmin centre x y z (m, camera axes)");
}

bool path_exists(const std::filesystem::path& p) {
  std::error_code ec;
  return std::filesystem::exists(p, ec);
}

void skip(const std::string& what, const std::filesystem::path& where) {
  std::printf("skipping %s: '%s' not found\n", what.c_str(), where.string().c_str());
}

void run_scan(const Settings& settings, const std::vector<SequenceSpec>& sequences) {
  print_scan_header(settings.options.selection_tau_px);
  const std::filesystem::path root(settings.data_dir);
  if (settings.only.empty()) {
    // KITTI object 000001.
    const std::filesystem::path object = root / "kitti_object" / "training";
    if (!path_exists(object)) {
      skip("KITTI object", object);
    } else {
      SingleFrame single;
      single.name = "kitti_object/000001";
      single.image = lcec::read_image_rgb((object / "image_2" / "000001.png").string());
      const auto calibration =
          lcec::read_kitti_object_calibration((object / "calib" / "000001.txt").string(), single.image.width(), single.image.height());
      single.camera = calibration.camera;
      single.T_true = calibration.T_camera_lidar;
      single.cloud = lcec::read_velodyne_bin((object / "velodyne" / "000001.bin").string());
      scan_frame(single, settings);
    }
    // nuScenes CAM_FRONT.
    const std::filesystem::path nuscenes = root / "nuscenes_mini_sample" / "calibration.json";
    if (!path_exists(nuscenes)) {
      skip("nuScenes", nuscenes);
    } else {
      const lcec::NuScenesSample sample = lcec::read_nuscenes_sample(nuscenes.string());
      const lcec::NuScenesCamera& front = sample.camera("CAM_FRONT");
      SingleFrame single;
      single.name = "nuscenes/CAM_FRONT";
      single.camera = front.calibration.camera;
      single.T_true = front.calibration.T_camera_lidar;
      single.cloud = lcec::read_nuscenes_bin(sample.lidar_file);
      single.image = lcec::read_image_rgb(front.image_file);
      const std::optional<lcec::Isometry3d> refined = scan_frame(single, settings);
      const auto apart = lcec::calibration_error(front.T_camera_lidar_motion_compensated, single.T_true);
      if (refined) {
        const auto from_compensated = lcec::calibration_error(*refined, front.T_camera_lidar_motion_compensated);
        std::printf("%-26s the motion-compensated extrinsic is %s from the static truth; the refined pose %s from it\n", "",
                    er_et(apart).c_str(), er_et(from_compensated).c_str());
      } else {
        std::printf("%-26s the motion-compensated extrinsic is %s from the static truth\n", "", er_et(apart).c_str());
      }
    }
    // PJLab scene_auto (distorted camera: the camera model applies it).
    const std::filesystem::path pjlab = root / "pjlab_opencalib" / "scene_auto";
    if (!path_exists(pjlab)) {
      skip("PJLab scene_auto", pjlab);
    } else {
      SingleFrame single;
      single.name = "pjlab/scene_auto";
      single.image = lcec::read_image_rgb((pjlab / "calib.png").string());
      single.camera =
          lcec::read_opencalib_intrinsics((pjlab / "center_camera-intrinsic.json").string(), single.image.width(), single.image.height());
      single.T_true = lcec::read_opencalib_extrinsics((pjlab / "top_center_lidar-to-center_camera-extrinsic.json").string());
      single.cloud = lcec::read_pcd((pjlab / "calib.pcd").string());
      scan_frame(single, settings);
    }
  }
  for (const SequenceSpec& spec : sequences) {
    const lcec::FrameSequence sequence = open_sequence(spec);
    SingleFrame single;
    single.name = spec.key + "/" + sequence.frame_ids.front();
    single.camera = sequence.calibration.camera;
    single.T_true = sequence.calibration.T_camera_lidar;
    single.cloud = lcec::read_velodyne_bin(sequence.lidar_files.front());
    single.image = lcec::read_image_rgb(sequence.image_files.front());
    scan_frame(single, settings);
  }
  std::printf("(refined: e_r deg / e_t m of the refinement from the truth; c@: mean min(DT, tau); view: edges from the front-facing\n"
              " LiDAR-origin view or from the truth's rotation; argmin: offset of the lowest cost on each axis, 0 = at the truth)\n");
}

}  // namespace

int main(int argc, char** argv) {
  Settings settings;
  const char* env = std::getenv("LCEC_DATA_DIR");
  settings.data_dir = (env != nullptr && *env != '\0') ? env : LCEC_DEFAULT_DATA_DIR;
  try {
    for (int i = 1; i < argc; ++i) {
      const std::string flag = argv[i];
      if (flag == "--scan") {
        settings.scan = true;
        continue;
      }
      if (flag == "--help" || flag == "-h") {
        std::cout << kUsage;
        return 0;
      }
      if (i + 1 >= argc) return usage("missing value after " + flag);
      const std::string value = argv[++i];
      if (flag == "--data") {
        settings.data_dir = value;
      } else if (flag == "--kitti-raw") {
        settings.kitti_raw_dir = value;
      } else if (flag == "--kitti360") {
        settings.kitti360_dir = value;
      } else if (flag == "--only") {
        if (value != "kitti-raw" && value != "kitti360") return usage("--only takes kitti-raw or kitti360, got '" + value + "'");
        settings.only = value;
      } else if (flag == "--frames") {
        settings.frame_counts = parse_frame_list(flag, value);
      } else if (flag == "--starts") {
        settings.starts = static_cast<int>(parse_integer(flag, value, 0, 100000));
      } else if (flag == "--seed") {
        settings.seed = static_cast<std::uint64_t>(parse_integer(flag, value, 0, std::numeric_limits<long long>::max()));
      } else if (flag == "--threads") {
        settings.options.num_threads = static_cast<int>(parse_integer(flag, value, 0, 1024));
      } else if (flag == "--far-range") {
        settings.options.far_range_m = parse_double(flag, value);
      } else if (flag == "--min-linearity") {
        settings.options.lidar.min_linearity = parse_double(flag, value);
      } else if (flag == "--min-points") {
        settings.options.lidar.min_points = static_cast<int>(parse_integer(flag, value, 0, 100000000));
      } else if (flag == "--gap") {
        settings.options.lidar.jumps.max_horizontal_gap_px = static_cast<int>(parse_integer(flag, value, 0, 1000));
      } else if (flag == "--median") {
        settings.options.canny.median_size = static_cast<int>(parse_integer(flag, value, 0, 5));
      } else {
        return usage("unknown argument '" + flag + "'");
      }
    }
    settings.options.validate();
  } catch (const BadArgument& e) {
    return usage(e.what());
  } catch (const lcec::InvalidArgument& e) {
    return usage(e.what());
  }

  const std::filesystem::path root(settings.data_dir);
  std::vector<SequenceSpec> sequences;
  const std::vector<SequenceSpec> all = {
      {"kitti-raw", settings.kitti_raw_dir.empty() ? (root / "kitti_raw_2011_09_26").string() : settings.kitti_raw_dir},
      {"kitti360", settings.kitti360_dir.empty() ? (root / "kitti360_2013_05_28").string() : settings.kitti360_dir}};
  for (const SequenceSpec& spec : all) {
    if (!settings.only.empty() && spec.key != settings.only) continue;
    if (!path_exists(spec.dir)) {
      skip(spec.key, spec.dir);
      continue;
    }
    sequences.push_back(spec);
  }

  try {
    const auto start = std::chrono::steady_clock::now();
    if (settings.scan) {
      run_scan(settings, sequences);
    } else {
      for (const SequenceSpec& spec : sequences) run_sequence(spec, settings);
    }
    std::printf("\ntotal %.1f s\n", seconds_since(start));
    return 0;
  } catch (const lcec::Error& e) {
    std::cerr << e.what() << '\n';
    return 1;
  }
}
