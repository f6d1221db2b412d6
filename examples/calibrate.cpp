// lcec-calibrate: the whole calibration (lcec::Calibrator) from a shell, on the built-in
// synthetic street sequence or on KITTI raw, KITTI-360, KITTI object or OpenCalib files.
// Run `lcec-calibrate --help` for the flags. Exit codes: 0 calibrated, 1 input error,
// 2 usage error, 3 the calibration ran and failed.
#include <lcec/core/metrics.hpp>
#include <lcec/core/random.hpp>
#include <lcec/io.hpp>
#include <lcec/pipeline/calibrator.hpp>
#include <lcec/pipeline/monitor.hpp>
#include <lcec/sim/street.hpp>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "cli_numbers.hpp"

namespace {

using lcec_examples::parse_double;
using lcec_examples::parse_integer;
using lcec_examples::UsageError;

namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

const char* const kHelp = R"(usage: lcec-calibrate [SOURCE] [OPTIONS]

Calibrates T_camera_lidar (p_camera = R p_lidar + t) from LiDAR scans and camera images.

Sources (at most one; none = the built-in synthetic street sequence):
  (none)                      synthetic scenes with known ground truth:
    --scenes N                  number of scenes (default 10)
    --beams 128|64|32|16        spinning LiDAR model (default 64; 128: an OS1-128-like one)
    --lidar spinning|livox      livox = a non-repetitive rosette scan, Avia-like (six
                                lasers over a 70 deg cone, 24k points a 0.1 s sweep)
    --seed S                    scene seed, also the seed of --initial-error (default 0)
    --sweeps N                  LiDAR sweeps accumulated per scene (default 1): sweep k
                                taken k --sweep-spacing metres back along the drive (and,
                                for livox, 0.1 s earlier each), merged with its pose
    --sweep-spacing M           metres between sweeps (default 1; 0 = a static rig)
    --sweep-noise "deg m"       odometry noise on those poses (default "0 0")
    --rig kitti|vehicle|side|rear|fisheye
                                the mounting (default kitti): vehicle = clouds in a vehicle
                                frame, camera 2.66 m from their origin, 1920x1280 distorted;
                                side = a camera looking left, 1920x1200 distorted; rear = a
                                camera looking back, 1440x1080 distorted; fisheye = a front
                                190 deg Kannala-Brandt lens, 1280x960. The prior's pose is
                                the rig's nominal mounting
  --kitti-raw DIR [--frames a:b[:step]]
                              a KITTI raw drive (image_02/data, velodyne_points/data, calib
                              files in DIR/calib, DIR or the date folder above)
  --kitti360 DIR [--frames a:b[:step]]
                              a KITTI-360 drive (calibration/, image_00/data_rect/,
                              velodyne_points/data/)
  --kitti-object DIR --ids 000001,000002
                              KITTI object frames; DIR holds calib/, image_2/, velodyne/
                              (e.g. kitti_object/training)
  --nuscenes JSON|DIR [--camera CAM_FRONT]
                              one nuScenes sample (calibration.json or its folder) and one of
                              its cameras; the prior's pose is the camera's nominal mounting
                              (LIDAR_TOP's +y is forward)
  --pcd FILE --image FILE --intrinsics JSON [--extrinsics JSON]
                              one OpenCalib frame; the extrinsics, when given, are the
                              ground truth of the error report
  --sequence LIST --intrinsics FILE [--extrinsics JSON] [--frames a:b[:step]]
                              your own frames: LIST has one "cloud image" pair per line
                              (# comments; paths relative to LIST's folder) or is JSON,
                              [{"cloud": ..., "image": ...}, ...]; clouds .pcd or .bin
                              (KITTI x y z intensity float32), *.pcd.bin nuScenes; points
                              with no return (a non-finite coordinate, or 0 0 0) are
                              dropped (the count is printed). FILE: OpenCalib JSON, a ROS camera_info YAML
                              (plumb_bob, or equidistant: a fisheye), OpenCV's calibration
                              YAML, or plain text "fx 0 cx 0 fy cy 0 0 1 [k1 k2 p1 p2 [k3]]"
  --frames a:b[:step] selects from the sorted frame list (--sequence: the list's order) as Python does: half-open [a, b),
  a or b may be left out (0, the end), step >= 1 (default 1); all frames when absent.
  The KITTI sets have ground truth (their calibration files).

Start of the search (default: the front-facing pose, "0 0 0 0 0 0"):
  --initial "m00 m01 ... m33"   16 numbers: T_camera_lidar, row-major 4x4
  --initial "x y z roll pitch yaw"
                              the camera centre in the LiDAR frame (metres) and the camera's
                              roll / pitch / yaw (degrees) relative to a camera looking along
                              LiDAR +x: roll about LiDAR x, pitch about y, yaw about z,
                              applied Z-Y-X, i.e.
                              T_camera_lidar = front_facing_rotation * [Rz(yaw) Ry(pitch) Rx(roll), C]^-1
  --initial-error "deg m"     start from the ground truth rotated by exactly deg degrees about
                              a random axis and its camera centre moved by exactly m metres
                              in a random direction (seeded by --seed; needs ground truth)
  --prior "deg m"             the mounting prior's uncertainty around that start (default
                              "15 1.5"): the truth is within deg degrees of its rotation and m
                              metres of its camera centre. Every search range follows from it;
                              a result at its bounds is status on_prior_boundary (exit code 3)

Stages:
  --coarse global|local|none  coarse dense edge alignment: global search + refinement
                              (default), refinement only, or off
  --rounds N                  DPCM + multi-scene PnP rounds (default 2)
  --edge-weight W             weight of the dense edge term in the joint refinement (default 0)
  --scan spinning|sparse|non-repetitive
                              the LiDAR's scan: sparse (32 beams) finds no column jumps and
                              takes edge directions across scan lines (not for 16 beams: see
                              the README); non-repetitive (a Livox-style rosette, no rings)
                              finds the LiDAR edges at half resolution and sets the edge
                              weight to 3 (default spinning; --lidar livox implies it)
  --views auto|N              virtual views per pathway: auto = Eq. (4), N = a fixed count
  --segmenter graph           the segmenter (graph: Felzenszwalb-Huttenlocher, the only one)
  --working-size N            longest image side of the image-side stages (default 1280;
                              0 = no limit); the intrinsics are scaled exactly
  --working-pixels N          most pixels of an image-side stage's image (default 600000,
                              about KITTI's 1242x375; 0 = no limit); both 0 = full resolution
  --view-fov DEG              for a fisheye: the field of view of the pinhole view the
                              image-side stages run on, along each axis (default 100)
  --lens-fov DEG              for a fisheye --intrinsics file: the lens's field of view
                              (e.g. 190; default: as far as the image corners)
  --threads N                 worker threads, 0 = all cores (default 0); same result at any N

Checking an extrinsic instead of calibrating:
  --check                     runs the miscalibration monitor over the frames with the
                              extrinsic of --initial (or the truth moved by --initial-error,
                              or the source's ground truth / --extrinsics): per frame its
                              offset and the decision (calibrated / drifted /
                              not_enough_evidence); exit code 0 calibrated, 3 otherwise.
                              A fisheye is watched through its pinhole view (--view-fov)

Deliberately broken input (to test the quality verdict, which should not say success):
  --pair-shift K              scan k is paired with image k + K (mod the frame count)
  --focal-scale F             the camera's fx and fy are multiplied by F (0.5 to 2)

Output:
  --output DIR                result.json, overlay_before.png, overlay_after.png
                              (default lcec_calibrate_out; created; never an input folder)
  --quiet                     no progress lines
  --help                      this text

Exit codes: 0 calibrated, 1 input error (unreadable or malformed file, wrong layout),
2 usage error, 3 the calibration ran but failed (status and reason printed).
)";

/// Python-like half-open slice of the frame list; absent ends stay empty.
struct FrameSlice {
  std::optional<long long> begin, end;
  long long step = 1;
};

struct Args {
  std::string source = "synthetic";  // synthetic, kitti-raw, kitti360, kitti-object, pcd, nuscenes, sequence
  std::string source_dir;            // the folder of a KITTI source
  std::optional<FrameSlice> frames;
  std::vector<std::string> ids;
  std::string pcd, image, intrinsics, extrinsics, sequence;
  std::string nuscenes, nuscenes_camera = "CAM_FRONT";  // calibration.json (or its folder), channel
  std::string rig = "kitti";
  int scenes = 10, beams = 64, sweeps = 1;
  bool livox = false;
  double sweep_spacing_m = 1.0;
  std::pair<double, double> sweep_noise{0.0, 0.0};  // deg, m
  std::uint64_t seed = 0;
  std::optional<lcec::Isometry3d> initial;
  std::optional<std::pair<double, double>> initial_error;  // degrees, metres
  std::optional<std::pair<double, double>> prior;          // degrees, metres
  lcec::CalibrationOptions options;
  // Deliberately broken inputs, to test the verdict: scan k with image k + pair_shift, and
  // the camera's focal lengths scaled.
  int pair_shift = 0;
  double focal_scale = 1.0;
  double lens_fov_deg = 0;  // 0: from the image corners
  std::string output = "lcec_calibrate_out";
  bool quiet = false, help = false, check = false;
};

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, separator)) parts.push_back(part);
  if (!text.empty() && text.back() == separator) parts.emplace_back();
  return parts;
}

std::vector<double> parse_numbers(const std::string& flag, const std::string& text) {
  std::vector<double> numbers;
  std::istringstream in(text);
  std::string token;
  while (in >> token) numbers.push_back(parse_double(flag, token));
  return numbers;
}

FrameSlice parse_frames(const std::string& text) {
  const std::vector<std::string> parts = split(text, ':');
  if (parts.size() != 2 && parts.size() != 3) throw UsageError("--frames: '" + text + "' is not a:b or a:b:step");
  constexpr long long kMax = 100000000;
  FrameSlice slice;
  if (!parts[0].empty()) slice.begin = parse_integer("--frames", parts[0], 0, kMax);
  if (!parts[1].empty()) slice.end = parse_integer("--frames", parts[1], 0, kMax);
  if (parts.size() == 3 && !parts[2].empty()) slice.step = parse_integer("--frames", parts[2], 1, kMax);
  // Empty whatever the data (indices are non-negative): a usage error, not an input error.
  if (slice.begin && slice.end && *slice.begin >= *slice.end) throw UsageError("--frames: '" + text + "' selects no frame (a >= b)");
  return slice;
}

/// T_camera_lidar = front_facing_rotation * [R_zyx(yaw, pitch, roll), C]^-1 (see --help).
lcec::Isometry3d pose_from_centre_and_angles(const std::vector<double>& v) {
  lcec::Isometry3d T_lidar_forward = lcec::Isometry3d::Identity();
  T_lidar_forward.linear() = (Eigen::AngleAxisd(v[5] * kDeg, Eigen::Vector3d::UnitZ()) *
                              Eigen::AngleAxisd(v[4] * kDeg, Eigen::Vector3d::UnitY()) *
                              Eigen::AngleAxisd(v[3] * kDeg, Eigen::Vector3d::UnitX()))
                                 .toRotationMatrix();
  T_lidar_forward.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
  return lcec::front_facing_rotation<double>() * T_lidar_forward.inverse();
}

lcec::Isometry3d parse_initial(const std::string& text) {
  const std::vector<double> v = parse_numbers("--initial", text);
  if (v.size() == 6) return pose_from_centre_and_angles(v);
  if (v.size() != 16) {
    throw UsageError("--initial: expected 16 numbers (a row-major 4x4) or 6 (x y z roll pitch yaw), got " + std::to_string(v.size()));
  }
  const Eigen::Matrix4d M = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(v.data());
  try {
    return lcec::isometry_from_matrix(M, "--initial");
  } catch (const lcec::Error& e) {
    throw UsageError(std::string(e.what()).substr(6));  // drop "lcec: ": the flag is named already
  }
}

Args parse_args(int argc, char** argv) {
  Args args;
  std::map<std::string, std::string> given;  // flag -> value, to refuse repeats and check combinations
  const std::vector<std::string> switches = {"--quiet", "--help", "--check"};
  const std::vector<std::string> valued = {"--kitti-raw", "--kitti360", "--kitti-object", "--pcd", "--image", "--intrinsics",
                                           "--extrinsics", "--nuscenes", "--sequence", "--camera", "--rig", "--frames", "--ids", "--scenes", "--beams", "--lidar", "--sweeps", "--sweep-spacing", "--sweep-noise", "--seed", "--initial",
                                           "--initial-error", "--prior", "--working-size", "--working-pixels", "--view-fov", "--lens-fov", "--coarse", "--rounds", "--edge-weight", "--scan", "--views", "--segmenter",
                                           "--threads", "--output", "--pair-shift", "--focal-scale"};
  const auto is_one_of = [](const std::string& s, const std::vector<std::string>& list) {
    return std::find(list.begin(), list.end(), s) != list.end();
  };
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (!is_one_of(flag, switches) && !is_one_of(flag, valued)) throw UsageError("unknown flag '" + flag + "'");
    if (given.count(flag)) throw UsageError(flag + " is given twice");
    std::string value;
    if (is_one_of(flag, valued)) {
      if (i + 1 >= argc) throw UsageError(flag + " needs a value");
      value = argv[++i];
    }
    given[flag] = value;
  }
  if (given.count("--help")) {
    args.help = true;
    return args;
  }
  const auto has = [&](const char* flag) { return given.count(flag) > 0; };

  std::vector<std::string> sources;
  for (const char* flag : {"--kitti-raw", "--kitti360", "--kitti-object", "--pcd", "--nuscenes", "--sequence"}) {
    if (has(flag)) sources.push_back(flag);
  }
  if (sources.size() > 1) throw UsageError("two sources: " + sources[0] + " and " + sources[1] + "; give one");
  if (!sources.empty()) args.source = sources[0].substr(2);
  const auto only_with = [&](const char* flag, const std::vector<std::string>& allowed, const std::string& what) {
    if (has(flag) && !is_one_of(args.source, allowed)) throw UsageError(std::string(flag) + " applies only to " + what);
  };
  only_with("--frames", {"kitti-raw", "kitti360", "sequence"}, "--kitti-raw, --kitti360 and --sequence");
  only_with("--ids", {"kitti-object"}, "--kitti-object");
  only_with("--image", {"pcd"}, "--pcd");
  for (const char* flag : {"--intrinsics", "--extrinsics"}) only_with(flag, {"pcd", "sequence"}, "--pcd and --sequence");
  only_with("--lens-fov", {"sequence"}, "--sequence");
  for (const char* flag : {"--scenes", "--beams", "--lidar", "--rig", "--sweeps", "--sweep-spacing", "--sweep-noise"}) {
    only_with(flag, {"synthetic"}, "the built-in synthetic sequence (no source)");
  }
  only_with("--camera", {"nuscenes"}, "--nuscenes");
  if (has("--nuscenes")) {
    args.nuscenes = given["--nuscenes"];
    if (has("--camera")) args.nuscenes_camera = given["--camera"];
  }
  if (has("--rig")) {
    args.rig = given["--rig"];
    if (!is_one_of(args.rig, {"kitti", "vehicle", "side", "rear", "fisheye"})) {
      throw UsageError("--rig: must be kitti, vehicle, side, rear or fisheye, got '" + args.rig + "'");
    }
  }

  if (has("--kitti-raw") || has("--kitti360") || has("--kitti-object")) args.source_dir = given["--" + args.source];
  if (has("--frames")) args.frames = parse_frames(given["--frames"]);
  if (args.source == "kitti-object") {
    if (!has("--ids")) throw UsageError("--kitti-object needs --ids (e.g. --ids 000001,000002)");
    args.ids = split(given["--ids"], ',');
    for (const std::string& id : args.ids) {
      if (id.empty() || id.find_first_of("/\\") != std::string::npos) throw UsageError("--ids: '" + given["--ids"] + "' has an empty or bad id");
    }
  }
  if (args.source == "pcd") {
    for (const char* flag : {"--image", "--intrinsics"}) {
      if (!has(flag)) throw UsageError(std::string("--pcd needs ") + flag);
    }
    args.pcd = given["--pcd"];
    args.image = given["--image"];
    args.intrinsics = given["--intrinsics"];
    if (has("--extrinsics")) args.extrinsics = given["--extrinsics"];
  }
  if (args.source == "sequence") {
    if (!has("--intrinsics")) throw UsageError("--sequence needs --intrinsics");
    args.sequence = given["--sequence"];
    args.intrinsics = given["--intrinsics"];
    if (has("--extrinsics")) args.extrinsics = given["--extrinsics"];
  }
  if (has("--scenes")) args.scenes = static_cast<int>(parse_integer("--scenes", given["--scenes"], 1, 1000));
  if (has("--sweeps")) args.sweeps = static_cast<int>(parse_integer("--sweeps", given["--sweeps"], 1, 50));
  if (has("--sweep-noise")) {
    const std::vector<double> v = parse_numbers("--sweep-noise", given["--sweep-noise"]);
    if (v.size() != 2 || !(v[0] >= 0) || !(v[1] >= 0)) throw UsageError("--sweep-noise: expected two numbers >= 0 (degrees, metres)");
    args.sweep_noise = {v[0], v[1]};
  }
  if (has("--beams")) {
    args.beams = static_cast<int>(parse_integer("--beams", given["--beams"], 16, 128));
    if (args.beams != 16 && args.beams != 32 && args.beams != 64 && args.beams != 128) {
      throw UsageError("--beams: must be 128, 64, 32 or 16, got " + given["--beams"]);
    }
  }
  if (has("--lidar")) {
    if (!is_one_of(given["--lidar"], {"spinning", "livox"})) throw UsageError("--lidar: must be spinning or livox, got '" + given["--lidar"] + "'");
    args.livox = given["--lidar"] == "livox";
    if (args.livox && has("--beams")) throw UsageError("--beams applies only to --lidar spinning");
  }
  if (has("--sweep-spacing")) {
    const std::vector<double> v = parse_numbers("--sweep-spacing", given["--sweep-spacing"]);
    if (v.size() != 1 || !(v[0] >= 0 && v[0] <= 100)) throw UsageError("--sweep-spacing: expected one number in [0, 100] (metres)");
    args.sweep_spacing_m = v[0];
  }
  if (has("--seed")) {
    args.seed = static_cast<std::uint64_t>(parse_integer("--seed", given["--seed"], 0, std::numeric_limits<long long>::max()));
  }
  if (has("--initial") && has("--initial-error")) throw UsageError("--initial and --initial-error: give one");
  if (has("--initial")) args.initial = parse_initial(given["--initial"]);
  if (has("--initial-error")) {
    const std::vector<double> v = parse_numbers("--initial-error", given["--initial-error"]);
    // An angle is at most 180 deg; an offset beyond 1 km is no calibration start.
    if (v.size() != 2 || !(v[0] >= 0 && v[0] <= 180) || !(v[1] >= 0 && v[1] <= 1000)) {
      throw UsageError("--initial-error: expected \"deg m\" with 0 <= deg <= 180 and 0 <= m <= 1000, got '" + given["--initial-error"] + "'");
    }
    if ((args.source == "pcd" || args.source == "sequence") && args.extrinsics.empty()) {
      throw UsageError("--initial-error needs ground truth: give --extrinsics with --" + args.source);
    }
    args.initial_error = std::make_pair(v[0], v[1]);
  }

  if (has("--prior")) {
    const std::vector<double> v = parse_numbers("--prior", given["--prior"]);
    if (v.size() != 2 || !(v[0] > 0) || !(v[1] > 0)) throw UsageError("--prior: expected two numbers > 0, \"deg m\", got '" + given["--prior"] + "'");
    args.prior = std::make_pair(v[0], v[1]);
  }

  lcec::CalibrationOptions& options = args.options;
  if (has("--scan") && !is_one_of(given["--scan"], {"spinning", "sparse", "non-repetitive"})) {
    throw UsageError("--scan: must be spinning, sparse or non-repetitive, got '" + given["--scan"] + "'");
  }
  // The preset first: the explicit flags below override it.
  if (has("--scan") ? given["--scan"] == "non-repetitive" : args.livox) options = lcec::non_repetitive_scan_options(options);
  if (has("--scan") && given["--scan"] == "sparse") options = lcec::sparse_scan_options(options);
  if (has("--pair-shift")) args.pair_shift = static_cast<int>(parse_integer("--pair-shift", given["--pair-shift"], 0, 100000));
  if (has("--focal-scale")) {
    args.focal_scale = parse_double("--focal-scale", given["--focal-scale"]);
    if (!(args.focal_scale >= 0.5 && args.focal_scale <= 2.0)) throw UsageError("--focal-scale: expected a factor in [0.5, 2]");
  }
  if (has("--working-size")) options.working_max_side = static_cast<int>(parse_integer("--working-size", given["--working-size"], 0, 100000));
  if (has("--lens-fov")) {
    args.lens_fov_deg = parse_double("--lens-fov", given["--lens-fov"]);
    if (!(args.lens_fov_deg > 0 && args.lens_fov_deg < 360)) throw UsageError("--lens-fov: expected degrees in (0, 360)");
  }
  if (has("--view-fov")) options.pinhole_view.max_fov_deg = parse_double("--view-fov", given["--view-fov"]);
  if (has("--working-pixels")) options.working_max_pixels = static_cast<long>(parse_integer("--working-pixels", given["--working-pixels"], 0, 1000000000));
  if (has("--coarse")) {
    const std::string& c = given["--coarse"];
    if (c == "global") {
      options.coarse = lcec::CoarseStage::global_search;
    } else if (c == "local") {
      options.coarse = lcec::CoarseStage::local;
    } else if (c == "none") {
      options.coarse = lcec::CoarseStage::none;
    } else {
      throw UsageError("--coarse: '" + c + "' is not one of global, local, none");
    }
  }
  if (has("--rounds")) options.matching_rounds = static_cast<int>(parse_integer("--rounds", given["--rounds"], 1, 100));
  if (has("--edge-weight")) {
    options.edge_term_weight = parse_double("--edge-weight", given["--edge-weight"]);
    if (options.edge_term_weight < 0) throw UsageError("--edge-weight: must be >= 0, got " + given["--edge-weight"]);
  }
  if (has("--views") && given["--views"] != "auto") {
    const int n = static_cast<int>(parse_integer("--views", given["--views"], 1, 1000));
    options.discriminator.counts.strategy = lcec::ViewCountStrategy::fixed;
    options.discriminator.counts.fixed_count = n;
    // view counts are clamped to n_max: let a fixed count above it through
    options.discriminator.counts.n_max = std::max(options.discriminator.counts.n_max, n);
  }
  if (has("--segmenter") && given["--segmenter"] != "graph") {
    throw UsageError("--segmenter: '" + given["--segmenter"] + "' is not one of: graph");
  }
  if (has("--threads")) options.num_threads = static_cast<int>(parse_integer("--threads", given["--threads"], 0, 1024));
  if (has("--output")) args.output = given["--output"];
  if (args.output.empty()) throw UsageError("--output: the folder name is empty");
  args.quiet = has("--quiet");
  args.check = has("--check");
  return args;
}

/// One scene as read from disk or generated.
struct Frame {
  Frame(std::string name_, std::vector<lcec::PointXYZI> cloud_, lcec::Image<lcec::Rgb8> image_,
        std::vector<std::vector<lcec::PointXYZI>> extra_sweeps_ = {}, std::vector<lcec::Isometry3d> T_scene_sweeps_ = {})
      : name(std::move(name_)), cloud(std::move(cloud_)), image(std::move(image_)), extra_sweeps(std::move(extra_sweeps_)),
        T_scene_sweeps(std::move(T_scene_sweeps_)) {}
  std::string name;
  std::vector<lcec::PointXYZI> cloud;
  lcec::Image<lcec::Rgb8> image;
  /// Further sweeps of the scene and the poses into its frame (--sweeps); `cloud` is the first.
  std::vector<std::vector<lcec::PointXYZI>> extra_sweeps;
  std::vector<lcec::Isometry3d> T_scene_sweeps;
};

/// What a source gives: the camera, the truth when known, and the frames, read one by one
/// (so that only the calibrator's copies and the first frame are held in memory).
struct Source {
  std::string description;
  lcec::PinholeCamerad camera;
  std::optional<lcec::KannalaBrandtCamerad> fisheye;  ///< the images' camera when set (then `camera` is unused)
  std::optional<lcec::Isometry3d> truth;
  /// The sensors' nominal mounting, the prior's pose when no --initial is given (none: the
  /// default prior, a forward camera at the cloud's origin).
  std::optional<lcec::Isometry3d> nominal;
  Eigen::Vector3d lidar_origin = Eigen::Vector3d::Zero();
  std::vector<std::string> names;
  std::function<Frame(std::size_t)> read;
  std::vector<fs::path> input_folders;  // never written to
};

std::vector<std::size_t> select_frames(std::size_t count, const std::optional<FrameSlice>& slice, const std::string& dir) {
  std::vector<std::size_t> selected;
  const auto n = static_cast<long long>(count);
  const long long begin = slice && slice->begin ? std::min(*slice->begin, n) : 0;
  const long long end = slice && slice->end ? std::min(*slice->end, n) : n;
  const long long step = slice ? slice->step : 1;
  for (long long i = begin; i < end; i += step) selected.push_back(static_cast<std::size_t>(i));
  if (selected.empty()) {
    throw lcec::InvalidArgument("--frames selects none of the " + std::to_string(count) + " frames of '" + dir + "'");
  }
  return selected;
}

Source kitti_sequence_source(const Args& args) {
  const bool raw = args.source == "kitti-raw";
  auto drive = std::make_shared<lcec::FrameSequence>(raw ? lcec::open_kitti_raw(args.source_dir) : lcec::open_kitti360(args.source_dir));
  const std::vector<std::size_t> selected = select_frames(drive->size(), args.frames, args.source_dir);
  Source source;
  source.description = std::string(raw ? "KITTI raw" : "KITTI-360") + " '" + args.source_dir + "', " + std::to_string(selected.size()) +
                       " of " + std::to_string(drive->size()) + " frames";
  source.camera = drive->calibration.camera;
  source.truth = drive->calibration.T_camera_lidar;
  for (const std::size_t i : selected) source.names.push_back(drive->frame_ids[i]);
  source.read = [drive, selected](std::size_t k) {
    const std::size_t i = selected[k];
    return Frame{drive->frame_ids[i], lcec::read_velodyne_bin(drive->lidar_files[i]), lcec::read_image_rgb(drive->image_files[i])};
  };
  source.input_folders = {fs::path(args.source_dir)};
  return source;
}

bool same_calibration(const lcec::CameraLidarCalibration& a, const lcec::CameraLidarCalibration& b) {
  const auto intrinsics = [](const lcec::PinholeCamerad& c) { return Eigen::Vector4d(c.fx(), c.fy(), c.cx(), c.cy()); };
  return a.camera.width() == b.camera.width() && a.camera.height() == b.camera.height() &&
         (intrinsics(a.camera) - intrinsics(b.camera)).cwiseAbs().maxCoeff() < 1e-9 &&
         (a.T_camera_lidar.matrix() - b.T_camera_lidar.matrix()).cwiseAbs().maxCoeff() < 1e-9;
}

Source kitti_object_source(const Args& args) {
  const fs::path dir(args.source_dir);
  if (!fs::is_directory(dir)) throw lcec::IoError("--kitti-object '" + args.source_dir + "' is not a folder");
  for (const char* part : {"calib", "image_2", "velodyne"}) {
    if (!fs::is_directory(dir / part)) {
      throw lcec::IoError("--kitti-object '" + args.source_dir + "' has no " + part + "/ folder (expected calib/, image_2/, velodyne/)");
    }
  }
  const auto file = [dir](const char* part, const std::string& id, const char* extension) { return (dir / part / (id + extension)).string(); };
  Source source;
  source.description = "KITTI object '" + args.source_dir + "', " + std::to_string(args.ids.size()) + " frames";
  // The calibration file does not give the image size: take it from each frame's image.
  std::optional<lcec::CameraLidarCalibration> first;
  for (const std::string& id : args.ids) {
    const lcec::ImageInfo info = lcec::read_image_info(file("image_2", id, ".png"));
    const lcec::CameraLidarCalibration calibration = lcec::read_kitti_object_calibration(file("calib", id, ".txt"), info.width, info.height);
    if (!first) {
      first = calibration;
    } else if (!same_calibration(*first, calibration)) {
      throw lcec::FormatError("'" + file("calib", id, ".txt") + "' (or its image size) differs from '" + file("calib", args.ids[0], ".txt") +
                              "': one calibration run needs frames of one camera and one extrinsic");
    }
  }
  source.camera = first->camera;
  source.truth = first->T_camera_lidar;
  source.names = args.ids;
  source.read = [file, ids = args.ids](std::size_t k) {
    return Frame{ids[k], lcec::read_velodyne_bin(file("velodyne", ids[k], ".bin")), lcec::read_image_rgb(file("image_2", ids[k], ".png"))};
  };
  source.input_folders = {dir};
  return source;
}

Source pcd_source(const Args& args) {
  Source source;
  source.description = "OpenCalib '" + args.pcd + "' + '" + args.image + "'";
  // Some OpenCalib files state the wrong image height (pjlab_opencalib): the image decides.
  const lcec::ImageInfo info = lcec::read_image_info(args.image);
  source.camera = lcec::read_opencalib_intrinsics(args.intrinsics, info.width, info.height);
  if (!args.extrinsics.empty()) source.truth = lcec::read_opencalib_extrinsics(args.extrinsics);
  source.names = {fs::path(args.pcd).stem().string()};
  source.read = [pcd = args.pcd, image = args.image](std::size_t) {
    Frame frame{fs::path(pcd).stem().string(), lcec::read_pcd(pcd), lcec::read_image_rgb(image)};
    if (const std::size_t dropped = lcec::drop_missing_returns(frame.cloud)) {
      std::cerr << "[read] " << pcd << ": dropped " << dropped << " points with no return (a non-finite coordinate, or 0 0 0)\n";
    }
    return frame;
  };
  for (const std::string& f : {args.pcd, args.image, args.intrinsics, args.extrinsics}) {
    if (!f.empty()) source.input_folders.push_back(fs::path(f).parent_path().empty() ? fs::path(".") : fs::path(f).parent_path());
  }
  return source;
}

/// A cloud file by its name: *.pcd, *.pcd.bin (nuScenes, 5 floats a point), *.bin (KITTI
/// Velodyne, 4 floats).
std::vector<lcec::PointXYZI> read_cloud_file(const std::string& path) {
  const std::string name = fs::path(path).filename().string();
  const auto ends_with = [&](const std::string& suffix) {
    return name.size() >= suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0;
  };
  if (ends_with(".pcd")) return lcec::read_pcd(path);
  if (ends_with(".pcd.bin")) return lcec::read_nuscenes_bin(path);
  if (ends_with(".bin")) return lcec::read_velodyne_bin(path);
  throw lcec::FormatError("'" + path + "': a cloud must be .pcd, .bin (KITTI x y z intensity) or .pcd.bin (nuScenes)");
}

Source sequence_source(const Args& args) {
  const std::vector<lcec::SequenceEntry> list = lcec::read_sequence_list(args.sequence);
  const std::vector<std::size_t> selected = select_frames(list.size(), args.frames, args.sequence);
  Source source;
  source.description = "sequence '" + args.sequence + "', " + std::to_string(selected.size()) + " of " + std::to_string(list.size()) + " frames";
  const auto posed = std::count_if(selected.begin(), selected.end(), [&list](std::size_t i) { return list[i].T_world_lidar.has_value(); });
  // Read and checked so that a list with poses works today; sweep accumulation will use them.
  if (posed > 0) source.description += " (" + std::to_string(posed) + " with a pose, not used by the calibration yet)";
  // The image decides the size (the intrinsics file may not state one).
  const lcec::ImageInfo info = lcec::read_image_info(list[selected[0]].image);
  const lcec::CameraModel model = lcec::read_camera_model(args.intrinsics, info.width, info.height, args.lens_fov_deg / 2);
  if (model.kind == lcec::CameraModel::Kind::fisheye) {
    source.fisheye = model.fisheye;
  } else {
    source.camera = model.pinhole;
  }
  if (!args.extrinsics.empty()) source.truth = lcec::read_opencalib_extrinsics(args.extrinsics);
  for (const std::size_t i : selected) source.names.push_back(fs::path(list[i].cloud).stem().string());
  source.read = [list, selected](std::size_t k) {
    const lcec::SequenceEntry& entry = list[selected[k]];
    Frame frame{fs::path(entry.cloud).stem().string(), read_cloud_file(entry.cloud), lcec::read_image_rgb(entry.image)};
    // Organised clouds mark missing returns with NaN (which the Calibrator refuses) or zeros.
    if (const std::size_t dropped = lcec::drop_missing_returns(frame.cloud)) {
      std::cerr << "[read] " << entry.cloud << ": dropped " << dropped << " points with no return (a non-finite coordinate, or 0 0 0)\n";
    }
    return frame;
  };
  source.input_folders.push_back(fs::path(args.sequence).parent_path().empty() ? fs::path(".") : fs::path(args.sequence).parent_path());
  for (const lcec::SequenceEntry& entry : list) {
    for (const std::string& f : {entry.cloud, entry.image}) source.input_folders.push_back(fs::path(f).parent_path());
  }
  return source;
}

/// Heading (deg, about LiDAR z from LiDAR +x) of each nuScenes camera's nominal mounting: the
/// car's forward axis is LIDAR_TOP's +y, the side cameras are turned 55 and 110 deg from it.
std::optional<double> nuscenes_heading_deg(const std::string& channel) {
  const std::map<std::string, double> yaw_from_forward = {{"CAM_FRONT", 0.0},         {"CAM_FRONT_LEFT", 55.0}, {"CAM_FRONT_RIGHT", -55.0},
                                                          {"CAM_BACK", 180.0},        {"CAM_BACK_LEFT", 110.0}, {"CAM_BACK_RIGHT", -110.0}};
  const auto it = yaw_from_forward.find(channel);
  if (it == yaw_from_forward.end()) return std::nullopt;
  return 90.0 + it->second;
}

Source nuscenes_source(const Args& args) {
  const fs::path given(args.nuscenes);
  const fs::path json = fs::is_directory(given) ? given / "calibration.json" : given;
  const lcec::NuScenesSample sample = lcec::read_nuscenes_sample(json.string());
  const lcec::NuScenesCamera& camera = sample.camera(args.nuscenes_camera);
  Source source;
  source.description = "nuScenes '" + json.string() + "', " + camera.name;
  source.camera = camera.calibration.camera;
  source.truth = camera.calibration.T_camera_lidar;
  if (const auto heading = nuscenes_heading_deg(camera.name)) {
    lcec::Isometry3d nominal = lcec::front_facing_rotation<double>();
    nominal.linear() = nominal.linear() * Eigen::AngleAxisd(-*heading * kPi / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    source.nominal = nominal;
  }
  source.names = {camera.name};
  source.read = [lidar = sample.lidar_file, image = camera.image_file, name = camera.name](std::size_t) {
    return Frame{name, lcec::read_nuscenes_bin(lidar), lcec::read_image_rgb(image)};
  };
  source.input_folders = {json.parent_path().empty() ? fs::path(".") : json.parent_path()};
  return source;
}

Source synthetic_source(const Args& args, bool quiet) {
  lcec::sim::StreetOptions options;
  options.scenes = args.scenes;
  options.seed = args.seed;
  options.lidar = args.livox ? lcec::sim::LidarModel::livox_rosette() : lcec::sim::LidarModel::with_beams(args.beams);
  options.sweeps = args.sweeps;
  options.sweep_spacing_m = args.sweep_spacing_m;
  options.sweep_pose_noise_deg = args.sweep_noise.first;
  options.sweep_pose_noise_m = args.sweep_noise.second;
  const lcec::sim::Rig rig = args.rig == "vehicle" ? lcec::sim::vehicle_frame_rig()
                             : args.rig == "side"  ? lcec::sim::side_camera_rig()
                             : args.rig == "rear"  ? lcec::sim::rear_camera_rig()
                             : args.rig == "fisheye" ? lcec::sim::fisheye_rig()
                                                   : lcec::sim::kitti_rig();
  rig.apply(options);
  // Larger images render at one ray per pixel (the working resolution averages them anyway).
  const int longest_side = options.fisheye ? std::max(options.fisheye->width(), options.fisheye->height())
                                          : std::max(options.camera.width(), options.camera.height());
  if (longest_side > 1280) options.supersample = 1;
  const std::string lidar = args.livox ? "Livox-like rosette" : std::to_string(args.beams) + " beams";
  if (!quiet) std::cerr << "generating " << args.scenes << " synthetic scenes (" << lidar << ", seed " << args.seed << ")\n";
  auto sequence = std::make_shared<lcec::sim::StreetSequence>(lcec::sim::make_street_sequence(options));
  Source source;
  source.description = "synthetic street, " + std::to_string(args.scenes) + " scenes, " + lidar + ", " +
                       (args.sweeps > 1 ? std::to_string(args.sweeps) + " sweeps a scene, " : std::string()) + rig.name + " rig, seed " +
                       std::to_string(args.seed);
  if (args.rig != "kitti") {
    source.nominal = rig.nominal_T_camera_cloud;
    source.lidar_origin = rig.nominal_lidar_origin;
  }
  source.camera = sequence->camera;
  source.fisheye = sequence->fisheye;
  source.truth = sequence->T_camera_lidar;
  for (std::size_t k = 0; k < sequence->scenes.size(); ++k) source.names.push_back("scene " + std::to_string(k));
  // Each scene is handed over once: move it out instead of holding two copies (--pair-shift
  // reads every scene twice, so it copies).
  source.read = [sequence, copy = args.pair_shift != 0](std::size_t k) {
    lcec::sim::SimScene& scene = sequence->scenes[k];
    if (copy) return Frame{"scene " + std::to_string(k), scene.cloud, scene.image, scene.extra_sweeps, scene.T_scene_sweeps};
    return Frame{"scene " + std::to_string(k), std::move(scene.cloud), std::move(scene.image), std::move(scene.extra_sweeps),
                 std::move(scene.T_scene_sweeps)};
  };
  return source;
}

Source open_source(const Args& args) {
  if (args.source == "kitti-raw" || args.source == "kitti360") return kitti_sequence_source(args);
  if (args.source == "kitti-object") return kitti_object_source(args);
  if (args.source == "pcd") return pcd_source(args);
  if (args.source == "nuscenes") return nuscenes_source(args);
  if (args.source == "sequence") return sequence_source(args);
  return synthetic_source(args, args.quiet);
}

void refuse_output_file(const std::string& output) {
  std::error_code ec;
  if (fs::exists(output, ec) && !fs::is_directory(output, ec)) throw UsageError("--output: '" + output + "' is an existing file, not a folder");
}

/// Refuses an --output that lies in an input folder; creates it.
void prepare_output(const std::string& output, const std::vector<fs::path>& input_folders) {
  const fs::path out(output);
  const fs::path out_abs = fs::weakly_canonical(fs::absolute(out));
  for (const fs::path& folder : input_folders) {
    const fs::path in_abs = fs::weakly_canonical(fs::absolute(folder));
    const fs::path relative = out_abs.lexically_relative(in_abs);
    if (!relative.empty() && *relative.begin() != "..") {
      throw UsageError("--output: '" + output + "' is inside the input folder '" + folder.string() + "'; inputs are never written to");
    }
  }
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw lcec::IoError("cannot create the output folder '" + output + "': " + ec.message());
}

std::string json_string(const std::string& s) {
  std::ostringstream out;
  out << '"';
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out << '\\' << c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out << "\\u" << std::hex << std::setw(4) << std::setfill('0') << static_cast<int>(c) << std::dec;
    } else {
      out << c;
    }
  }
  out << '"';
  return out.str();
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream out;
  out << std::setprecision(12) << v;
  return out.str();
}

template <class Vector>
std::string json_array(const Vector& v) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + json_number(v(i));
  return s + "]";
}

std::string json_matrix(const lcec::Isometry3d& T) {
  std::string s = "[";
  for (int r = 0; r < 4; ++r) s += (r ? ", " : "") + json_array(Eigen::Vector4d(T.matrix().row(r).transpose()));
  return s + "]";
}

/// The covariance's 1-sigma: rotation (degrees), translation (metres); NaN when unknown.
std::pair<Eigen::Vector3d, Eigen::Vector3d> sigmas(const Eigen::Matrix<double, 6, 6>& covariance) {
  const Eigen::Matrix<double, 6, 1> s = covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  return {s.head<3>() / kDeg, s.tail<3>()};
}

std::string json_offset(const lcec::PoseOffset& o) {
  return "{\"rotation_deg\": " + json_array(o.rotation_deg) + ", \"centre_m\": " + json_array(o.centre_m) + "}";
}

std::string json_quality(const lcec::QualityReport& q) {
  std::string s = "{\"verdict\": " + json_string(lcec::to_string(q.verdict)) + ", \"reason\": " + json_string(q.reason) +
                  ", \"sigma\": {\"rotation_deg\": " + json_array(q.sigma_rotation_deg) + ", \"centre_m\": " + json_array(q.sigma_centre_m) +
                  "}, \"independent_estimates\": " + std::to_string(q.independent_estimates) + ", \"edge_shift\": " + json_offset(q.edge_shift) + ", \"focal_contrast\": " + json_number(q.focal_contrast) +
                  ", \"coarse_offset\": " + json_offset(q.coarse_offset) + ", \"depth_split\": " + json_offset(q.depth_split) + ", \"scene_edge_mean\": " + json_offset(q.scene_edge_mean) + ", \"scan_line_gap_deg\": " + json_number(q.scan_line_gap_deg);
  for (const auto& [name, offsets] : {std::pair{"scene_pnp", &q.scene_pnp}, std::pair{"scene_edges", &q.scene_edges}}) {
    s += std::string(", \"") + name + "\": [";
    for (std::size_t k = 0; k < offsets->size(); ++k) s += (k ? ", " : "") + json_offset((*offsets)[k]);
    s += "]";
  }
  return s + "}";
}

void write_json(const std::string& path, const Source& source, const lcec::CalibrationResult<double>& result,
                const std::optional<lcec::CalibrationError<double>>& error, double reading_seconds) {
  const Eigen::Quaterniond q(result.T_camera_lidar.linear());
  const auto [sigma_r, sigma_t] = sigmas(result.covariance);
  const auto uncertainty = result.uncertainty();
  const lcec::StageTimings& t = result.timings;
  std::ostringstream j;
  j << "{\n  \"source\": " << json_string(source.description) << ",\n  \"status\": " << json_string(lcec::to_string(result.status))
    << ",\n  \"reason\": " << json_string(result.reason) << ",\n  \"T_camera_lidar\": " << json_matrix(result.T_camera_lidar)
    << ",\n  \"quaternion_wxyz\": " << json_array(Eigen::Vector4d(q.w(), q.x(), q.y(), q.z()))
    << ",\n  \"translation_m\": " << json_array(result.T_camera_lidar.translation())
    << ",\n  \"sigma\": {\"rotation_deg\": " << json_array(sigma_r) << ", \"translation_m\": " << json_array(sigma_t) << "}"
    << ",\n  \"uncertainty\": {\"rotation_deg\": " << json_array(uncertainty.rotation_deg) << ", \"centre_m\": " << json_array(uncertainty.centre_m)
    << ", \"from\": " << json_string(uncertainty.from_prior ? "prior" : "independent estimates") << "}"
    << ",\n  \"quality\": " << json_quality(result.quality)
    << ",\n  \"prior\": {\"rotation_deg\": " << json_number(result.prior.rotation_deg) << ", \"centre_m\": " << json_number(result.prior.centre_m) << "}"
    << ",\n  \"T_start\": " << json_matrix(result.T_start) << ",\n  \"T_coarse\": " << json_matrix(result.T_coarse)
    << ",\n  \"timings_s\": {\"reading\": " << json_number(reading_seconds) << ", \"discriminator\": " << json_number(t.discriminator)
    << ", \"edge_preparation\": " << json_number(t.edge_preparation) << ", \"coarse_alignment\": " << json_number(t.coarse_alignment)
    << ", \"matching\": " << json_number(t.matching) << ", \"pose\": " << json_number(t.pose) << ", \"quality\": " << json_number(t.quality) << ", \"total\": " << json_number(t.total)
    << "},\n  \"n_intensity\": " << result.n_intensity << ",\n  \"n_depth\": " << result.n_depth
    << ",\n  \"correspondences\": " << result.correspondences << ",\n  \"rounds\": " << result.rounds << ",\n  \"scenes\": [";
  for (std::size_t k = 0; k < result.scenes.size(); ++k) {
    const lcec::SceneReport<double>& s = result.scenes[k];
    j << (k ? "," : "") << "\n    {\"name\": " << json_string(k < source.names.size() ? source.names[k] : "") << ", \"points\": " << s.points
      << ", \"n_intensity\": " << s.n_intensity << ", \"n_depth\": " << s.n_depth << ", \"edge_points\": " << s.edge_points
      << ", \"textural_correspondences\": " << s.textural_correspondences << ", \"spatial_correspondences\": " << s.spatial_correspondences
      << ", \"reliable_correspondences\": " << s.reliable_correspondences << ", \"note\": " << json_string(s.note) << "}";
  }
  j << "\n  ]";
  if (source.truth) {
    j << ",\n  \"T_camera_lidar_truth\": " << json_matrix(*source.truth)
      << ",\n  \"error_per_axis\": " << json_offset(lcec::pose_offset(result.T_camera_lidar, *source.truth));
  }
  if (error) {
    const lcec::CalibrationError<double>& e = *error;
    j << ",\n  \"error\": {\"rotation_deg\": " << json_number(e.rotation_deg) << ", \"yaw_deg\": " << json_number(e.yaw_deg)
      << ", \"pitch_deg\": " << json_number(e.pitch_deg) << ", \"roll_deg\": " << json_number(e.roll_deg)
      << ", \"translation_m\": " << json_number(e.translation_m) << ", \"x_m\": " << json_number(e.x_m) << ", \"y_m\": " << json_number(e.y_m)
      << ", \"z_m\": " << json_number(e.z_m) << ", \"geodesic_deg\": " << json_number(e.geodesic_deg) << "}";
  }
  j << "\n}\n";
  std::ofstream file(path, std::ios::binary);
  file << j.str();
  file.close();
  if (!file) throw lcec::IoError("cannot write '" + path + "'");
}

void print_result(const lcec::CalibrationResult<double>& result, const std::optional<lcec::CalibrationError<double>>& error,
                  const std::optional<lcec::Isometry3d>& truth, double reading_seconds) {
  const Eigen::Quaterniond q(result.T_camera_lidar.linear());
  const Eigen::Vector3d t = result.T_camera_lidar.translation();
  const auto [sigma_r, sigma_t] = sigmas(result.covariance);
  const auto uncertainty = result.uncertainty();
  const lcec::StageTimings& s = result.timings;
  std::cout << std::fixed << "status: " << lcec::to_string(result.status) << (result.reason.empty() ? "" : " (" + result.reason + ")")
            << "\nT_camera_lidar:\n"
            << std::setprecision(6) << result.T_camera_lidar.matrix() << "\nquaternion (w x y z): " << q.w() << " " << q.x() << " " << q.y()
            << " " << q.z() << "\ntranslation (m): " << t.x() << " " << t.y() << " " << t.z() << std::setprecision(4)
            << "\nprior: " << result.prior.rotation_deg << " deg / " << result.prior.centre_m << " m around the start"
            << "\nquality: " << lcec::to_string(result.quality.verdict) << (result.quality.reason.empty() ? "" : " (" + result.quality.reason + ")")
            << "\n1-sigma: rotation " << uncertainty.rotation_deg.transpose() << " deg (camera x y z), camera centre "
            << uncertainty.centre_m.transpose() << " m (cloud x y z), "
            << (uncertainty.from_prior ? "the prior's (not vouched for)" : "from the independent estimates")
            << "\n1-sigma (independent estimates): rotation " << result.quality.sigma_rotation_deg.transpose()
            << " deg (camera x y z), camera centre " << result.quality.sigma_centre_m.transpose() << " m (cloud x y z), with the floor of scan lines "
            << result.quality.scan_line_gap_deg << " deg apart"
            << "\n1-sigma (joint cost curvature only): rotation " << sigma_r.transpose() << " deg, translation " << sigma_t.transpose() << " m"
            << "\ncorrespondences: " << result.correspondences << " from " << result.n_intensity << " intensity and " << result.n_depth
            << " depth views, " << result.rounds << " rounds" << std::setprecision(3) << "\ntimings (s): reading " << reading_seconds
            << ", discriminator " << s.discriminator << ", edge preparation " << s.edge_preparation << ", coarse " << s.coarse_alignment
            << ", matching " << s.matching << ", pose " << s.pose << ", quality " << s.quality << ", calibration total " << s.total << "\n";
  if (error) std::cout << *error << "\n";
  if (truth) {
    const lcec::PoseOffset e = lcec::pose_offset(result.T_camera_lidar, *truth);
    std::cout << std::setprecision(4) << "error per axis: rotation " << e.rotation_deg.transpose() << " deg, camera centre " << e.centre_m.transpose() << " m\n";
  }
}

/// --check: the miscalibration monitor over the source's frames against `T`, seen through
/// `camera` (its pinhole or its fisheye model).
template <class Camera>
int check(const Source& source, const Camera& camera, const lcec::Isometry3d& T, const Args& args) {
  lcec::MonitorOptions options;
  options.lidar_origin = source.lidar_origin;
  options.edges.num_threads = args.options.num_threads;
  options.pinhole_view = args.options.pinhole_view;
  lcec::MiscalibrationMonitor<double, Camera> monitor(camera, T, options);
  if (source.truth) {
    const lcec::CalibrationError<double> e = lcec::calibration_error(T, *source.truth);
    std::cout << "checking an extrinsic " << e.rotation_deg << " deg / " << e.translation_m << " m from the ground truth\n";
  }
  lcec::MonitorReport report = monitor.decision();
  double seconds = 0;
  for (std::size_t k = 0; k < source.names.size(); ++k) {
    const Frame frame = source.read(k);
    const auto t0 = std::chrono::steady_clock::now();
    report = monitor.push(frame.cloud, frame.image);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cout << std::setprecision(3) << "frame " << k << " (" << frame.name << "): ";
    if (report.used) {
      std::cout << "offset " << report.offset.rotation_deg.norm() << " deg / " << report.offset.centre_m.norm() << " m";
    } else {
      std::cout << "skipped (" << report.note << ")";
    }
    std::cout << "; " << lcec::to_string(report.decision) << " (" << report.reason << ")\n";
  }
  std::cout << "check: " << lcec::to_string(report.decision) << " after " << source.names.size() << " frames (" << report.reason << "); "
            << std::fixed << std::setprecision(1) << 1e3 * seconds / static_cast<double>(std::max<std::size_t>(1, source.names.size())) << " ms per frame\n";
  return report.decision == lcec::MonitorDecision::calibrated ? 0 : 3;
}

/// Calibrates `source`'s frames seen through `camera` (its pinhole or its fisheye model).
template <class Camera>
int calibrate(const Source& source, Camera camera, const std::optional<lcec::Isometry3d>& guess, Args& args,
              std::chrono::steady_clock::time_point t_read) {
  if (args.focal_scale != 1.0) camera = camera.with_focal_scale(args.focal_scale);
  lcec::Calibrator<double, lcec::GraphSegmenter, lcec::NoDepthEstimator, Camera> calibrator(camera, args.options);
  if (!args.quiet) {
    calibrator.set_progress([](const lcec::CalibrationProgress& p) {
      std::cerr << "[" << p.stage << "] " << (p.scene >= 0 ? "scene " + std::to_string(p.scene) + ": " : "") << p.message << "\n";
    });
  }
  std::optional<Frame> first;
  for (std::size_t k = 0; k < source.names.size(); ++k) {
    Frame frame = source.read(k);
    if (args.pair_shift % static_cast<int>(source.names.size()) != 0) {
      frame.image = source.read((k + static_cast<std::size_t>(args.pair_shift)) % source.names.size()).image;
    }
    if (!frame.extra_sweeps.empty()) {
      std::vector<lcec::Sweep<std::vector<lcec::PointXYZI>>> sweeps{{frame.cloud, lcec::Isometry3d::Identity()}};
      for (std::size_t s = 0; s < frame.extra_sweeps.size(); ++s) sweeps.push_back({frame.extra_sweeps[s], frame.T_scene_sweeps[s]});
      if (guess) {
        calibrator.add_scene(sweeps, frame.image, *guess);
      } else {
        calibrator.add_scene(sweeps, frame.image);
      }
    } else if (guess) {
      calibrator.add_scene(frame.cloud, frame.image, *guess);
    } else {
      calibrator.add_scene(frame.cloud, frame.image);
    }
    if (!args.quiet) {
      std::cerr << "[read] scene " << k << " (" << frame.name << "): " << frame.cloud.size() << " points, " << frame.image.width() << "x"
                << frame.image.height() << " image\n";
    }
    if (!first) first = std::move(frame);
  }
  const double reading_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_read).count();

  const lcec::CalibrationResult<double> result = calibrator.solve();
  std::optional<lcec::CalibrationError<double>> error;
  if (source.truth) error = lcec::calibration_error(result.T_camera_lidar, *source.truth);
  std::cout << "source: " << source.description << "\n";
  const lcec::PinholeCamerad& working = calibrator.working_camera();
  std::cout << "working resolution: " << working.width() << "x" << working.height() << (source.fisheye ? " pinhole view" : "") << " (images "
            << camera.width() << "x" << camera.height() << (source.fisheye ? ", fisheye" : "") << ")\n";
  print_result(result, error, source.truth, reading_seconds);

  const fs::path out(args.output);
  write_json((out / "result.json").string(), source, result, error, reading_seconds);
  lcec::write_png((out / "overlay_before.png").string(), lcec::draw_projected_points(first->image, first->cloud, camera, result.T_start));
  lcec::write_png((out / "overlay_after.png").string(),
                  lcec::draw_projected_points(first->image, first->cloud, camera, result.T_camera_lidar));
  std::cout << "wrote " << (out / "result.json").string() << ", overlay_before.png, overlay_after.png\n";
  if (!result.ok()) {
    std::cerr << "lcec-calibrate: calibration failed: " << lcec::to_string(result.status) << ": " << result.reason << "\n";
    return 3;
  }
  return 0;
}

int run(Args& args) {
  // Checked before the source is read, which may take a while.
  refuse_output_file(args.output);
  const auto t_read = std::chrono::steady_clock::now();
  Source source = open_source(args);
  prepare_output(args.output, source.input_folders);
  if (args.initial_error && !source.truth) throw UsageError("--initial-error needs ground truth, which " + source.description + " lacks");

  std::optional<lcec::Isometry3d> guess = args.initial;
  if (args.initial_error) {
    lcec::Random random(args.seed);
    guess = lcec::perturbed_pose(*source.truth, args.initial_error->first, args.initial_error->second, random);
  }
  if (args.check) {
    if (!guess && !source.truth) throw UsageError("--check needs an extrinsic: --initial, or a source with ground truth (--extrinsics)");
    const lcec::Isometry3d& T = guess ? *guess : *source.truth;
    return source.fisheye ? check(source, *source.fisheye, T, args) : check(source, source.camera, T, args);
  }
  // args.options is filled in place: a copy of the disengaged optional prior trips GCC 12's
  // -Wmaybe-uninitialized.
  lcec::CalibrationOptions& options = args.options;
  if (args.prior || source.nominal || !source.lidar_origin.isZero()) {
    lcec::MountingPrior prior;
    if (guess) {
      prior.T_camera_lidar = *guess;
    } else if (source.nominal) {
      prior.T_camera_lidar = *source.nominal;
    }
    if (args.prior) {
      prior.rotation_deg = args.prior->first;
      prior.centre_m = args.prior->second;
    }
    prior.lidar_origin = source.lidar_origin;
    options.prior = prior;
  }
  if (source.fisheye) return calibrate(source, *source.fisheye, guess, args, t_read);
  return calibrate(source, source.camera, guess, args, t_read);
}

}  // namespace

int main(int argc, char** argv) {
  try {
    Args args = parse_args(argc, argv);
    if (args.help) {
      std::cout << kHelp;
      return 0;
    }
    return run(args);
  } catch (const UsageError& e) {
    std::cerr << "lcec-calibrate: " << e.what() << "; see --help\n";
    return 2;
  } catch (const lcec::Error& e) {
    std::cerr << "lcec-calibrate: " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "lcec-calibrate: " << e.what() << "\n";
    return 1;
  }
}
