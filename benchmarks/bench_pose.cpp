/// \file
/// bench_pose: speed and accuracy of lcec's pose stage, side by side with the peers.
///
///   1. Robust PnP (solve_pnp_ransac) on synthetic KITTI-like 3D-2D correspondences, against
///      cv::solvePnPRansac (P3P, EPnP, SQPnP kernels, and USAC MAGSAC++) on the same data,
///      each followed by cv::solvePnPRefineLM on its inliers as lcec ends with LM on its own
///      (rows "+LM", the ones lcec's accuracy goals compare with), and as returned ("no LM").
///   2. Joint refinement (refine_pose over a std::vector of ReprojectionTerm, one per scene)
///      of 20 scenes x 1000 correspondences, against Ceres with an angle-axis parameterisation.
///
/// Every table prints time and accuracy together (STYLE.md: "a benchmark reports quality and
/// speed together"): median time, median and worst error, failures. Data are generated
/// outside the timed region; each case is warmed up once; times are std::chrono::steady_clock
/// around the library call alone. Everything is single-threaded (lcec is; OpenCV is set to 1
/// thread, Ceres is given 1 thread). Build with -DCMAKE_BUILD_TYPE=Release: the header line
/// says whether the binary was optimised. Exit status 1 when a goal is missed, after printing
/// everything.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/metrics.hpp"
#include "lcec/core/random.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/pose/gauss_newton.hpp"
#include "lcec/pose/pnp_ransac.hpp"
#include "lcec/pose/robust_cost.hpp"
#include "lcec/sim/correspondences.hpp"

// The peers' headers are SYSTEM includes (benchmarks/CMakeLists.txt); the pragmas cover the
// warnings that still leak from their templates instantiated in this file.
#if defined(LCEC_HAVE_OPENCV) || defined(LCEC_HAVE_CERES)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wcast-qual"
#pragma GCC diagnostic ignored "-Woverloaded-virtual"
#endif
#if defined(LCEC_HAVE_OPENCV)
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/core/version.hpp>
#endif
#if defined(LCEC_HAVE_CERES)
#include <ceres/ceres.h>
#include <ceres/rotation.h>
#include <ceres/version.h>
#endif
#if defined(LCEC_HAVE_OPENCV) || defined(LCEC_HAVE_CERES)
#pragma GCC diagnostic pop
#endif

#if defined(LCEC_HAVE_OPENCV)
// SOLVEPNP_SQPNP appeared in OpenCV 4.5.3, the UsacParams overload of solvePnPRansac in 4.5.0.
#define LCEC_CV_AT_LEAST(major, minor, revision)                                                                          \
  (CV_VERSION_MAJOR > (major) || (CV_VERSION_MAJOR == (major) && CV_VERSION_MINOR > (minor)) ||                         \
   (CV_VERSION_MAJOR == (major) && CV_VERSION_MINOR == (minor) && CV_VERSION_REVISION >= (revision)))
#define LCEC_CV_HAS_SQPNP LCEC_CV_AT_LEAST(4, 5, 3)
#define LCEC_CV_HAS_USAC LCEC_CV_AT_LEAST(4, 5, 0)
#endif

namespace {

using lcec::Isometry3d;
using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Clock = std::chrono::steady_clock;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
// A trial fails when the solver reports failure or its estimate is off by more than this.
constexpr double kFailRotationDeg = 1.0;
constexpr double kFailTranslationM = 0.10;

double elapsed_ms(Clock::time_point start, Clock::time_point stop) { return std::chrono::duration<double, std::milli>(stop - start).count(); }

/// Median (mean of the two middle values for an even count); NaN for an empty set.
double median(std::vector<double> values) {
  if (values.empty()) return kNaN;
  const std::size_t mid = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid), values.end());
  double m = values[mid];
  if (values.size() % 2 == 0) m = (m + *std::max_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(mid))) / 2.0;
  return m;
}

double maximum(const std::vector<double>& values) { return values.empty() ? kNaN : *std::max_element(values.begin(), values.end()); }

// ---- the scene: KITTI-like camera and extrinsics -------------------------------------------

lcec::PinholeCamerad kitti_camera() { return lcec::PinholeCamerad(721.5377, 721.5377, 609.5593, 172.854, 1242, 375); }

/// The KITTI axis swap (LiDAR x forward, y left, z up -> camera z forward, x right, y down)
/// times a small random rotation (each axis uniform in +-2 deg, fixed seed), t ~ KITTI's.
Isometry3d kitti_T_camera_lidar() {
  Mat3 R_axes;
  R_axes << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  lcec::Random random(20240611);
  const Vec3 omega(random.uniform(-2.0, 2.0) * kDegToRad, random.uniform(-2.0, 2.0) * kDegToRad, random.uniform(-2.0, 2.0) * kDegToRad);
  Isometry3d T = Isometry3d::Identity();
  T.linear() = R_axes * lcec::so3_exp<double>(omega);
  T.translation() = Vec3(0.06, -0.08, -0.27);
  return T;
}

/// The 1-minute load average (Linux), or "unknown": times on a shared machine are only
/// comparable at a similar load.
std::string load_average() {
  std::FILE* file = std::fopen("/proc/loadavg", "r");
  if (file == nullptr) return "unknown";
  char buffer[64] = {};
  const bool read = std::fgets(buffer, sizeof buffer, file) != nullptr;
  std::fclose(file);
  if (!read) return "unknown";
  std::string text(buffer);
  return text.substr(0, text.find(' '));
}

void print_header() {
  std::printf("bench_pose: lcec pose stage, time and accuracy together\n");
#if defined(__OPTIMIZE__) && defined(NDEBUG)
  const char* build = "optimised, NDEBUG (Release-like)";
#elif defined(__OPTIMIZE__)
  const char* build = "optimised, assertions ON (RelWithDebInfo-like?)";
#else
  const char* build = "NOT optimised (Debug): times are meaningless";
#endif
#if defined(__VERSION__)
  const char* compiler = __VERSION__;
#else
  const char* compiler = "unknown";
#endif
  std::printf("build: %s; compiler %s; Eigen %d.%d.%d (%s)\n", build, compiler, EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION,
              EIGEN_MINOR_VERSION, Eigen::SimdInstructionSetsInUse());
  std::printf("machine: %u hardware threads, load average %s at start; every solver runs single-threaded\n",
              std::thread::hardware_concurrency(), load_average().c_str());
#if defined(LCEC_HAVE_OPENCV)
  std::printf("OpenCV: found (%s, cv::setNumThreads(1))", CV_VERSION);
#else
  std::printf("OpenCV: NOT found (RANSAC peers skipped)");
#endif
#if defined(LCEC_HAVE_CERES)
  std::printf("; Ceres: found (%s, 1 thread)\n", CERES_VERSION_STRING);
#else
  std::printf("; Ceres: NOT found (refinement peer skipped)\n");
#endif
}

// ---- part 1: RANSAC PnP ---------------------------------------------------------------------

struct PnpData {
  std::vector<Vec3> points_lidar;
  std::vector<Vec2> pixels;
#if defined(LCEC_HAVE_OPENCV)
  std::vector<cv::Point3d> cv_points;
  std::vector<cv::Point2d> cv_pixels;
#endif
};

/// One solver call: success flag, estimate, time of the call alone, iterations (-1: unknown).
struct Estimate {
  bool ok = false;
  Isometry3d T = Isometry3d::Identity();
  double ms = 0;
  int iterations = -1;
};

struct TrialSummary {
  std::string method;
  bool refined = true;  // ends with LM on its inliers, as lcec does: the accuracy goals compare with these rows
  bool available = true;
  std::string unavailable_reason;
  int trials = 0, solved = 0, failures = 0;
  double median_ms = kNaN, median_rotation_deg = kNaN, worst_rotation_deg = kNaN, median_translation_cm = kNaN,
         worst_translation_cm = kNaN, median_iterations = kNaN;
};

/// Warms `solve` up once on the first data set, then runs it on every data set (seed = trial).
template <class Solve>
TrialSummary run_trials(const std::string& method, bool refined, const std::vector<PnpData>& data, const Isometry3d& T_true, Solve&& solve) {
  TrialSummary summary;
  summary.method = method;
  summary.refined = refined;
  summary.trials = static_cast<int>(data.size());
  (void)solve(data.front(), std::uint64_t{0});  // warm-up: caches, lazy allocations, first-touch pages
  std::vector<double> times, rotations, translations, iterations;
  for (std::size_t trial = 0; trial < data.size(); ++trial) {
    const Estimate estimate = solve(data[trial], static_cast<std::uint64_t>(trial));
    times.push_back(estimate.ms);
    if (estimate.iterations >= 0) iterations.push_back(estimate.iterations);
    if (!estimate.ok || !estimate.T.matrix().allFinite()) {
      ++summary.failures;
      continue;
    }
    ++summary.solved;
    const lcec::CalibrationError<double> error = lcec::calibration_error(estimate.T, T_true);
    rotations.push_back(error.rotation_deg);
    translations.push_back(100.0 * error.translation_m);
    if (error.rotation_deg > kFailRotationDeg || error.translation_m > kFailTranslationM) ++summary.failures;
  }
  summary.median_ms = median(times);
  summary.median_rotation_deg = median(rotations);
  summary.worst_rotation_deg = maximum(rotations);
  summary.median_translation_cm = median(translations);
  summary.worst_translation_cm = maximum(translations);
  summary.median_iterations = median(iterations);
  return summary;
}

[[maybe_unused]] TrialSummary unavailable(const std::string& method, const std::string& reason) {
  TrialSummary summary;
  summary.method = method;
  summary.available = false;
  summary.unavailable_reason = reason;
  return summary;
}

void print_ransac_table(const std::vector<TrialSummary>& rows) {
  std::printf("  %-22s %7s %8s %8s %9s %9s %8s %8s %5s %6s\n", "method", "solved", "med ms", "x lcec", "med rot", "max rot", "med t",
              "max t", "fails", "iters");
  std::printf("  %-22s %7s %8s %8s %9s %9s %8s %8s %5s %6s\n", "", "", "", "time", "deg", "deg", "cm", "cm", "", "(med)");
  const double lcec_ms = rows.front().median_ms;
  for (const TrialSummary& row : rows) {
    if (!row.available) {
      std::printf("  %-22s unavailable: %s\n", row.method.c_str(), row.unavailable_reason.c_str());
      continue;
    }
    char iterations[16] = "-";
    if (std::isfinite(row.median_iterations)) std::snprintf(iterations, sizeof iterations, "%.0f", row.median_iterations);
    std::printf("  %-22s %3d/%-3d %8.3f %8.2f %9.4f %9.4f %8.3f %8.3f %5d %6s\n", row.method.c_str(), row.solved, row.trials,
                row.median_ms, row.median_ms / lcec_ms, row.median_rotation_deg, row.worst_rotation_deg, row.median_translation_cm,
                row.worst_translation_cm, row.failures, iterations);
  }
}

#if defined(LCEC_HAVE_OPENCV)
Isometry3d from_rvec_tvec(const cv::Mat& rvec, const cv::Mat& tvec) {
  cv::Mat R_cv;
  cv::Rodrigues(rvec, R_cv);
  Isometry3d T = Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = R_cv.at<double>(r, c);
    T.translation()(r) = tvec.at<double>(r);
  }
  return T;
}

cv::Mat camera_matrix(const lcec::PinholeCamerad& camera) {
  return (cv::Mat_<double>(3, 3) << camera.fx(), 0, camera.cx(), 0, camera.fy(), camera.cy(), 0, 0, 1);
}

/// cv::solvePnPRefineLM from rvec / tvec on the inliers, under lcec's rule (only with >= 6
/// inliers), with OpenCV's default stopping rule (20 iterations or a relative step below
/// FLT_EPSILON).
void refine_on_inliers(const PnpData& data, const cv::Mat& K, const cv::Mat& inliers, cv::Mat& rvec, cv::Mat& tvec) {
  if (inliers.total() < 6) return;
  std::vector<cv::Point3d> points;
  std::vector<cv::Point2d> pixels;
  for (std::size_t k = 0; k < inliers.total(); ++k) {
    const int i = inliers.at<int>(static_cast<int>(k));
    points.push_back(data.cv_points[static_cast<std::size_t>(i)]);
    pixels.push_back(data.cv_pixels[static_cast<std::size_t>(i)]);
  }
  cv::solvePnPRefineLM(points, pixels, K, cv::noArray(), rvec, tvec);
}

/// cv::solvePnPRansac with OpenCV's classic RANSAC (its RNG is internal and fixed, so the
/// seed is unused). It refits on the inliers at the end with `flags` (EPnP for P3P), then,
/// when `refine`, runs LM on them (timed with the call).
Estimate opencv_ransac(const PnpData& data, const cv::Mat& K, int flags, bool refine) {
  const cv::Mat no_distortion;
  cv::Mat rvec, tvec, inliers;
  Estimate estimate;
  const Clock::time_point start = Clock::now();
  try {
    estimate.ok = cv::solvePnPRansac(data.cv_points, data.cv_pixels, K, no_distortion, rvec, tvec, false, 10000, 8.0f, 0.9999, inliers, flags);
    if (estimate.ok && refine) refine_on_inliers(data, K, inliers, rvec, tvec);
  } catch (const cv::Exception&) {
    estimate.ok = false;
  }
  estimate.ms = elapsed_ms(start, Clock::now());
  if (estimate.ok && !rvec.empty() && !tvec.empty()) {
    estimate.T = from_rvec_tvec(rvec, tvec);
  } else {
    estimate.ok = false;
  }
  return estimate;
}

#if LCEC_CV_HAS_USAC
/// USAC through the UsacParams overload, set up as OpenCV's own USAC_MAGSAC preset
/// (MAGSAC++ score, sigma-consensus local optimisation with 50-point samples and 10 rounds,
/// uniform sampling), with our threshold, confidence and iteration cap; LM on the inliers
/// after it when `refine`, as opencv_ransac.
Estimate opencv_usac_magsac(const PnpData& data, const cv::Mat& K, std::uint64_t seed, bool refine) {
  cv::UsacParams params;
  params.threshold = 8.0;
  params.confidence = 0.9999;
  params.maxIterations = 10000;
  params.score = cv::SCORE_METHOD_MAGSAC;
  params.loMethod = cv::LOCAL_OPTIM_SIGMA;
  params.loSampleSize = 50;
  params.loIterations = 10;
  params.sampler = cv::SAMPLING_UNIFORM;
  params.isParallel = false;
  params.randomGeneratorState = static_cast<int>(seed);
  cv::Mat K_in_out = K.clone();  // InputOutputArray: left as is when given
  const cv::Mat no_distortion;
  cv::Mat rvec, tvec, inliers;
  Estimate estimate;
  const Clock::time_point start = Clock::now();
  try {
    estimate.ok = cv::solvePnPRansac(data.cv_points, data.cv_pixels, K_in_out, no_distortion, rvec, tvec, inliers, params);
    if (estimate.ok && refine) refine_on_inliers(data, K, inliers, rvec, tvec);
  } catch (const cv::Exception&) {
    estimate.ok = false;
  }
  estimate.ms = elapsed_ms(start, Clock::now());
  if (estimate.ok && !rvec.empty() && !tvec.empty()) {
    estimate.T = from_rvec_tvec(rvec, tvec);
  } else {
    estimate.ok = false;
  }
  return estimate;
}
#endif
#endif

struct RansacCase {
  int count;
  double outlier_ratio;
  std::vector<TrialSummary> rows;  // rows[0] is lcec
};

RansacCase run_ransac_case(const lcec::PinholeCamerad& camera, const Isometry3d& T_true, int count, double outlier_ratio, int trials) {
  std::vector<PnpData> data(static_cast<std::size_t>(trials));
  for (int trial = 0; trial < trials; ++trial) {
    lcec::sim::CorrespondenceOptions options;
    options.count = count;
    options.outlier_ratio = outlier_ratio;
    options.noise_px = 2.0;
    options.min_depth = 4.0;
    options.max_depth = 60.0;
    options.outlier_min_offset_px = 10.0;
    options.seed = static_cast<std::uint64_t>(trial);
    lcec::sim::CorrespondenceSet<double> set = lcec::sim::make_correspondences(camera, T_true, options);
    PnpData& d = data[static_cast<std::size_t>(trial)];
    d.points_lidar = std::move(set.points_lidar);
    d.pixels = std::move(set.pixels);
#if defined(LCEC_HAVE_OPENCV)
    for (const Vec3& p : d.points_lidar) d.cv_points.emplace_back(p.x(), p.y(), p.z());
    for (const Vec2& u : d.pixels) d.cv_pixels.emplace_back(u.x(), u.y());
#endif
  }

  RansacCase result{count, outlier_ratio, {}};
  result.rows.push_back(run_trials("lcec LO-RANSAC P3P", true, data, T_true, [&](const PnpData& d, std::uint64_t seed) {
    lcec::PnpRansacOptions options;
    options.ransac.max_error = 8.0;
    options.ransac.confidence = 0.9999;
    options.ransac.seed = seed;
    Estimate estimate;
    const Clock::time_point start = Clock::now();
    const lcec::PnpRansacResult<double> solved = lcec::solve_pnp_ransac(d.points_lidar, d.pixels, camera, options);
    estimate.ms = elapsed_ms(start, Clock::now());
    estimate.ok = solved.ok();
    estimate.T = solved.T_camera_lidar;
    estimate.iterations = solved.iterations;
    return estimate;
  }));

#if defined(LCEC_HAVE_OPENCV)
  const cv::Mat K = camera_matrix(camera);
  const auto classic = [&](const std::string& name, int flags) {
    for (const bool refine : {true, false}) {
      result.rows.push_back(run_trials(name + (refine ? " +LM" : " no LM"), refine, data, T_true,
                                       [&](const PnpData& d, std::uint64_t) { return opencv_ransac(d, K, flags, refine); }));
    }
  };
  classic("cv P3P+EPnP", cv::SOLVEPNP_P3P);
  classic("cv EPNP", cv::SOLVEPNP_EPNP);
#if LCEC_CV_HAS_SQPNP
  classic("cv SQPNP", cv::SOLVEPNP_SQPNP);
#else
  result.rows.push_back(unavailable("cv SQPNP", "SOLVEPNP_SQPNP needs OpenCV >= 4.5.3, this is " CV_VERSION));
#endif
#if LCEC_CV_HAS_USAC
  for (const bool refine : {true, false}) {
    result.rows.push_back(run_trials(refine ? "cv USAC_MAGSAC +LM" : "cv USAC_MAGSAC no LM", refine, data, T_true,
                                     [&](const PnpData& d, std::uint64_t seed) { return opencv_usac_magsac(d, K, seed, refine); }));
  }
#else
  result.rows.push_back(unavailable("cv USAC_MAGSAC", "the UsacParams overload needs OpenCV >= 4.5.0, this is " CV_VERSION));
#endif
#endif
  return result;
}

// ---- part 2: joint refinement ---------------------------------------------------------------

struct Scene {
  std::vector<Vec3> points_lidar;
  std::vector<Vec2> pixels;
  std::vector<double> depth_factors;  // Eq. (8)'s e - K_j
  std::vector<Vec3> inlier_points;    // the true inliers, for the least-squares reference
  std::vector<Vec2> inlier_pixels;
};

struct JointEstimate {
  bool ok = false;
  Isometry3d T = Isometry3d::Identity();
  double ms = 0;
  int iterations = 0;
  double final_cost = kNaN;
  std::string status;
};

struct JointSummary {
  std::string method;
  int runs = 0;
  double median_ms = kNaN;
  JointEstimate last;
  bool deterministic = true;  // every run gave the same pose
};

/// Warms `solve` up once, then runs it `runs` times from the same start.
template <class Solve>
JointSummary run_joint(const std::string& method, int runs, Solve&& solve) {
  JointSummary summary;
  summary.method = method;
  summary.runs = runs;
  const JointEstimate first = solve();  // warm-up
  std::vector<double> times;
  for (int run = 0; run < runs; ++run) {
    summary.last = solve();
    times.push_back(summary.last.ms);
    if (!summary.last.T.isApprox(first.T, 1e-12)) summary.deterministic = false;
  }
  summary.median_ms = median(times);
  return summary;
}

template <class Loss>
JointEstimate lcec_joint(const Isometry3d& T_start, const std::vector<lcec::ReprojectionTerm<double, lcec::PinholeCamerad, Loss>>& terms) {
  JointEstimate estimate;
  const Clock::time_point start = Clock::now();
  const lcec::LmResult<double> result = lcec::refine_pose(T_start, terms, lcec::LmOptions{});
  estimate.ms = elapsed_ms(start, Clock::now());
  estimate.ok = result.ok();
  estimate.T = result.T_refined;
  estimate.iterations = result.iterations;
  estimate.final_cost = result.final_cost;
  estimate.status = std::string(lcec::to_string(result.status)) + ": " + result.reason;
  return estimate;
}

#if defined(LCEC_HAVE_CERES)
/// Pinhole reprojection residual (pixels) of one correspondence, pose as angle-axis + t.
struct CeresReprojection {
  CeresReprojection(const Vec3& point, const Vec2& pixel, const lcec::PinholeCamerad& camera)
      : p{point.x(), point.y(), point.z()}, u(pixel.x()), v(pixel.y()), fx(camera.fx()), fy(camera.fy()), cx(camera.cx()), cy(camera.cy()) {}

  template <class T>
  bool operator()(const T* angle_axis, const T* translation, T* residual) const {
    const T point[3] = {T(p[0]), T(p[1]), T(p[2])};
    T q[3];
    ceres::AngleAxisRotatePoint(angle_axis, point, q);
    q[0] += translation[0];
    q[1] += translation[1];
    q[2] += translation[2];
    if (!(q[2] > T(1e-3))) return false;  // behind the camera (lcec's kMinDepth); never hit from these starts
    residual[0] = T(fx) * q[0] / q[2] + T(cx) - T(u);
    residual[1] = T(fy) * q[1] / q[2] + T(cy) - T(v);
    return true;
  }

  double p[3];
  double u, v, fx, fy, cx, cy;
};

/// The joint problem in Ceres: 20 x 1000 residual blocks of size 2 on two parameter blocks,
/// one shared ceres::CauchyLoss(2). Ceres minimises 1/2 sum rho(|r|^2) with
/// rho(s) = a^2 log(1 + s / a^2), i.e. sum a^2/2 log(1 + |r|^2 / a^2): exactly lcec's
/// CauchyLoss{c = a} cost, so the two final costs are directly comparable.
class CeresJoint {
 public:
  CeresJoint(const std::vector<Scene>& scenes, const lcec::PinholeCamerad& camera) : problem_(problem_options()) {
    for (const Scene& scene : scenes) {
      for (std::size_t i = 0; i < scene.points_lidar.size(); ++i) {
        problem_.AddResidualBlock(new ceres::AutoDiffCostFunction<CeresReprojection, 2, 3, 3>(
                                      new CeresReprojection(scene.points_lidar[i], scene.pixels[i], camera)),
                                  &loss_, angle_axis_, translation_);
      }
    }
  }

  JointEstimate solve(const Isometry3d& T_start, ceres::LinearSolverType linear_solver) {
    const Eigen::AngleAxisd start_rotation(T_start.linear());
    const Vec3 aa = start_rotation.angle() * start_rotation.axis();
    for (int k = 0; k < 3; ++k) {
      angle_axis_[k] = aa(k);
      translation_[k] = T_start.translation()(k);
    }
    ceres::Solver::Options options;
    options.linear_solver_type = linear_solver;
    options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    options.num_threads = 1;
    options.max_num_iterations = lcec::LmOptions{}.max_iterations;
    options.function_tolerance = lcec::LmOptions{}.function_tolerance;  // same relative-decrease test as lcec's
    options.gradient_tolerance = lcec::LmOptions{}.gradient_tolerance;
    options.parameter_tolerance = lcec::LmOptions{}.step_tolerance;
    options.logging_type = ceres::SILENT;
    options.minimizer_progress_to_stdout = false;
    ceres::Solver::Summary summary;
    JointEstimate estimate;
    const Clock::time_point start = Clock::now();
    ceres::Solve(options, &problem_, &summary);
    estimate.ms = elapsed_ms(start, Clock::now());
    estimate.ok = summary.IsSolutionUsable();
    Mat3 R;
    ceres::AngleAxisToRotationMatrix(angle_axis_, R.data());  // column-major, as Eigen's default
    estimate.T.linear() = R;
    estimate.T.translation() = Vec3(translation_[0], translation_[1], translation_[2]);
    estimate.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
    estimate.final_cost = summary.final_cost;
    estimate.status = ceres::TerminationTypeToString(summary.termination_type);
    return estimate;
  }

 private:
  static ceres::Problem::Options problem_options() {
    ceres::Problem::Options options;
    options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;  // one loss shared by all blocks, owned here
    return options;
  }

  ceres::CauchyLoss loss_{2.0};  // declared before problem_: outlives it
  double angle_axis_[3] = {0, 0, 0};
  double translation_[3] = {0, 0, 0};
  ceres::Problem problem_;
};
#endif

void print_joint_row(const JointSummary& row, const Isometry3d& T_true, double lcec_ms) {
  const lcec::CalibrationError<double> error = lcec::calibration_error(row.last.T, T_true);
  std::printf("  %-34s %4d %8.3f %7.2f %9.4f %8.3f %6d %12.2f  %s%s\n", row.method.c_str(), row.runs, row.median_ms,
              row.median_ms / lcec_ms, error.rotation_deg, 100.0 * error.translation_m, row.last.iterations, row.last.final_cost,
              row.last.ok ? "" : "NOT OK ", row.last.status.c_str());
  if (!row.deterministic) std::printf("  %-34s (runs disagreed on the pose)\n", "");
}

struct JointResults {
  double angle_deg, distance_m;
  double lcec_cauchy_ms = kNaN, lcec_depth_ms = kNaN, ceres_best_ms = kNaN;
  double lcec_rotation_deg = kNaN, lcec_translation_cm = kNaN;
  bool lcec_ok = false;
};

}  // namespace

int main() {
  print_header();
#if defined(LCEC_HAVE_OPENCV)
  cv::setNumThreads(1);
#endif
  const Clock::time_point run_start = Clock::now();
  const lcec::PinholeCamerad camera = kitti_camera();
  const Isometry3d T_true = kitti_T_camera_lidar();
  std::printf("camera: fx = fy = 721.5377, cx = 609.5593, cy = 172.854, 1242 x 375; T_camera_lidar = KITTI axes x small rotation,\n");
  std::printf("        t = (0.06, -0.08, -0.27) m; points uniform over the image at depths 4-60 m\n");
  std::printf("failure: solver reports failure, or error > %.0f deg or > %.0f cm (Eq. 17 metrics: Euler-norm rotation, camera centre)\n",
              kFailRotationDeg, 100 * kFailTranslationM);

  // ---- 1. RANSAC PnP
  std::printf("\n== 1. RANSAC PnP: 2 px noise per axis, outliers uniform in the image >= 10 px off; threshold 8 px, confidence 0.9999\n");
  std::printf("   lcec: PnpRansacOptions{ransac.max_error = 8, confidence = 0.9999, seed = trial} (P3P LO-RANSAC, SQPnP+LM refits,\n");
  std::printf("   final LM on the inliers). OpenCV: solvePnPRansac(iterationsCount 10000, reprojectionError 8, confidence 0.9999),\n");
  std::printf("   which refits on its inliers at the end (EPnP for P3P/EPNP, SQPnP for SQPNP, USAC's own polish). Rows '+LM' then run\n");
  std::printf("   solvePnPRefineLM on those inliers (when >= 6, as lcec; OpenCV's default stopping rule), timed with the call:\n");
  std::printf("   like lcec's final LM, so accuracies compare like for like, and the goals use only them; rows 'no LM' are as returned.\n");
  std::printf("   Same data, threshold and error measure (vs the true pose) for every row; lcec and OpenCV each on 1 thread.\n");
  std::printf("   Fresh data per trial (seed = trial). 'x lcec time' = peer median time / lcec median time (> 1: lcec faster).\n");
  std::vector<RansacCase> cases;
  for (const int count : {200, 1000, 5000}) {
    for (const double outlier_ratio : {0.3, 0.6}) {
      const int trials = count <= 1000 ? 50 : 20;
      std::printf("\n-- N = %d, %.0f %% outliers, %d trials\n", count, 100 * outlier_ratio, trials);
      cases.push_back(run_ransac_case(camera, T_true, count, outlier_ratio, trials));
      print_ransac_table(cases.back().rows);
      std::fflush(stdout);
    }
  }

  // ---- 2. joint refinement
  constexpr int kScenes = 20, kPerScene = 1000, kLcecRuns = 30;
  std::printf("\n== 2. Joint refinement: %d scenes x %d correspondences = %d (x2 scalar residuals), 1 px noise, 20 %% outliers\n", kScenes,
              kPerScene, kScenes * kPerScene);
  std::printf("   lcec: refine_pose(T_start, std::vector of %d ReprojectionTerm<double, PinholeCamerad, Loss>, LmOptions{}).\n", kScenes);
  std::printf("   DepthWeighted: DepthWeightedLoss{H = 10, guard = 1} x depth_weight_factors (paper's d_g; depths at the true pose).\n");
  std::printf("   LSQ reference: plain least squares on the true inliers only (the accuracy an oracle outlier filter would give).\n");
#if defined(LCEC_HAVE_CERES)
  std::printf("   Ceres: AutoDiffCostFunction<2, 3, 3> with AngleAxisRotatePoint, CauchyLoss(2) (same cost as lcec's c = 2 px),\n");
  std::printf("   LM, 1 thread, function/gradient/parameter tolerance = lcec's 1e-10, max 50 iterations; time = ceres::Solve only.\n");
#endif
  std::printf("   Time = median over the runs after one warm-up; rot/t = final error; 'x lcec' = time / lcec Cauchy time.\n");
  std::vector<Scene> scenes(kScenes);
  for (int s = 0; s < kScenes; ++s) {
    lcec::sim::CorrespondenceOptions options;
    options.count = kPerScene;
    options.outlier_ratio = 0.2;
    options.noise_px = 1.0;
    options.min_depth = 4.0;
    options.max_depth = 60.0;
    options.outlier_min_offset_px = 10.0;
    options.seed = 1000 + static_cast<std::uint64_t>(s);
    lcec::sim::CorrespondenceSet<double> set = lcec::sim::make_correspondences(camera, T_true, options);
    Scene& scene = scenes[static_cast<std::size_t>(s)];
    scene.points_lidar = std::move(set.points_lidar);
    scene.pixels = std::move(set.pixels);
    std::vector<double> depths;
    for (std::size_t i = 0; i < scene.points_lidar.size(); ++i) {
      depths.push_back((T_true * scene.points_lidar[i]).z());
      if (set.is_inlier[i]) {
        scene.inlier_points.push_back(scene.points_lidar[i]);
        scene.inlier_pixels.push_back(scene.pixels[i]);
      }
    }
    const auto [depth_min, depth_max] = std::minmax_element(depths.begin(), depths.end());
    scene.depth_factors = lcec::depth_weight_factors(depths, *depth_min, *depth_max);
  }
  // Terms are views: built after `scenes` is complete, so no vector reallocates under them.
  using CauchyTerm = lcec::ReprojectionTerm<double, lcec::PinholeCamerad, lcec::CauchyLoss>;
  using DepthTerm = lcec::ReprojectionTerm<double, lcec::PinholeCamerad, lcec::DepthWeightedLoss>;
  using SquaredTerm = lcec::ReprojectionTerm<double, lcec::PinholeCamerad, lcec::SquaredLoss>;
  std::vector<CauchyTerm> cauchy_terms;
  std::vector<DepthTerm> depth_terms;
  std::vector<SquaredTerm> reference_terms;
  for (const Scene& scene : scenes) {
    cauchy_terms.emplace_back(camera, scene.points_lidar, scene.pixels, lcec::CauchyLoss{2.0});
    depth_terms.emplace_back(camera, scene.points_lidar, scene.pixels, lcec::DepthWeightedLoss{}, scene.depth_factors);
    reference_terms.emplace_back(camera, scene.inlier_points, scene.inlier_pixels);
  }
#if defined(LCEC_HAVE_CERES)
  const Clock::time_point build_start = Clock::now();
  CeresJoint ceres_joint(scenes, camera);
  const double ceres_build_ms = elapsed_ms(build_start, Clock::now());
#endif

  std::vector<JointResults> joint_results;
  const std::pair<double, double> starts[] = {{2.0, 0.10}, {5.0, 0.30}};
  for (std::size_t k = 0; k < 2; ++k) {
    const auto [angle_deg, distance_m] = starts[k];
    lcec::Random random(77 + k);
    const Isometry3d T_start = lcec::perturbed_pose(T_true, angle_deg, distance_m, random);
    const lcec::CalibrationError<double> start_error = lcec::calibration_error(T_start, T_true);
    std::printf("\n-- start %.0f deg / %.0f cm off (measured: %.3f deg, %.2f cm)\n", angle_deg, 100 * distance_m, start_error.rotation_deg,
                100 * start_error.translation_m);
    std::printf("  %-34s %4s %8s %7s %9s %8s %6s %12s  %s\n", "method", "runs", "med ms", "x lcec", "rot deg", "t cm", "iters", "final cost",
                "status");
    const JointSummary cauchy = run_joint("lcec Cauchy(c = 2 px)", kLcecRuns, [&] { return lcec_joint(T_start, cauchy_terms); });
    const JointSummary depth = run_joint("lcec DepthWeighted(H = 10 px)", kLcecRuns, [&] { return lcec_joint(T_start, depth_terms); });
    const JointSummary reference = run_joint("lcec LSQ, true inliers (reference)", kLcecRuns, [&] { return lcec_joint(T_start, reference_terms); });
    print_joint_row(cauchy, T_true, cauchy.median_ms);
    print_joint_row(depth, T_true, cauchy.median_ms);
    print_joint_row(reference, T_true, cauchy.median_ms);
    JointResults results{angle_deg, distance_m};
    results.lcec_cauchy_ms = cauchy.median_ms;
    results.lcec_depth_ms = depth.median_ms;
    const lcec::CalibrationError<double> cauchy_error = lcec::calibration_error(cauchy.last.T, T_true);
    results.lcec_rotation_deg = cauchy_error.rotation_deg;
    results.lcec_translation_cm = 100 * cauchy_error.translation_m;
    results.lcec_ok = cauchy.last.ok;
#if defined(LCEC_HAVE_CERES)
    for (const auto& [name, solver] : {std::pair<const char*, ceres::LinearSolverType>{"Ceres Cauchy(2) DENSE_NORMAL_CHOL", ceres::DENSE_NORMAL_CHOLESKY},
                                       std::pair<const char*, ceres::LinearSolverType>{"Ceres Cauchy(2) DENSE_QR", ceres::DENSE_QR}}) {
      const ceres::LinearSolverType linear_solver = solver;
      // as many runs as fit in ~2 s, between 5 and 30
      const double probe_ms = ceres_joint.solve(T_start, linear_solver).ms;
      const int runs = std::clamp(static_cast<int>(2000.0 / std::max(probe_ms, 1e-3)), 5, 30);
      const JointSummary peer = run_joint(name, runs, [&] { return ceres_joint.solve(T_start, linear_solver); });
      print_joint_row(peer, T_true, cauchy.median_ms);
      results.ceres_best_ms = std::isfinite(results.ceres_best_ms) ? std::min(results.ceres_best_ms, peer.median_ms) : peer.median_ms;
    }
#endif
    joint_results.push_back(results);
    std::fflush(stdout);
  }
#if defined(LCEC_HAVE_CERES)
  std::printf("  (Ceres problem construction, %d residual blocks: %.1f ms, not timed; lcec's term construction is not timed either)\n",
              kScenes * kPerScene, ceres_build_ms);
#endif

  // ---- goals
  std::printf("\n== Goals (accuracy against the best OpenCV '+LM' row, refined like lcec)\n");
  std::vector<std::string> missed;
  const auto find_case = [&](int count, double outlier_ratio) -> const RansacCase* {
    for (const RansacCase& c : cases) {
      if (c.count == count && std::abs(c.outlier_ratio - outlier_ratio) < 1e-9) return &c;
    }
    return nullptr;
  };
  const struct {
    int count;
    double outlier_ratio, budget_ms;
  } goals[] = {{1000, 0.3, 1.3}, {1000, 0.6, 5.0}, {5000, 0.6, 8.0}};
  for (const auto& goal : goals) {
    const RansacCase* c = find_case(goal.count, goal.outlier_ratio);
    if (c == nullptr) continue;
    const TrialSummary& lcec_row = c->rows.front();
    double best_rotation = kNaN, best_translation = kNaN;
    for (std::size_t r = 1; r < c->rows.size(); ++r) {
      const TrialSummary& row = c->rows[r];
      if (!row.available || !row.refined || !std::isfinite(row.median_rotation_deg)) continue;
      best_rotation = std::isfinite(best_rotation) ? std::min(best_rotation, row.median_rotation_deg) : row.median_rotation_deg;
      best_translation = std::isfinite(best_translation) ? std::min(best_translation, row.median_translation_cm) : row.median_translation_cm;
    }
    const bool fast = lcec_row.median_ms <= goal.budget_ms;
    const bool reliable = lcec_row.failures == 0;
    char name[64];
    std::snprintf(name, sizeof name, "RANSAC N = %d / %.0f %%", goal.count, 100 * goal.outlier_ratio);
    if (!fast) missed.push_back(std::string(name) + " time");
    if (!reliable) missed.push_back(std::string(name) + " failures");
    std::printf("  %s: %.3f ms (goal <= %.1f) %s; failures %d %s", name, lcec_row.median_ms, goal.budget_ms, fast ? "MET" : "MISSED",
                lcec_row.failures, reliable ? "MET" : "MISSED");
    if (std::isfinite(best_rotation)) {
      // "at least as good": within 5 % of the best peer's median (a margin for trial-to-trial noise)
      const bool accurate = lcec_row.median_rotation_deg <= 1.05 * best_rotation && lcec_row.median_translation_cm <= 1.05 * best_translation;
      std::printf("; accuracy %.4f deg / %.3f cm vs best peer %.4f deg / %.3f cm %s\n", lcec_row.median_rotation_deg,
                  lcec_row.median_translation_cm, best_rotation, best_translation, accurate ? "MET" : "MISSED");
      if (!accurate) missed.push_back(std::string(name) + " accuracy");
    } else {
      std::printf("; accuracy %.4f deg / %.3f cm (no peer)\n", lcec_row.median_rotation_deg, lcec_row.median_translation_cm);
    }
  }
  for (const JointResults& r : joint_results) {
    char name[64];
    std::snprintf(name, sizeof name, "joint 20k from %.0f deg / %.0f cm", r.angle_deg, 100 * r.distance_m);
    const bool cauchy_fast = r.lcec_cauchy_ms <= 5.0, depth_fast = r.lcec_depth_ms <= 5.0;
    std::printf("  %s: lcec Cauchy %.3f ms (goal <= 5) %s, DepthWeighted %.3f ms %s; %.4f deg / %.3f cm%s", name, r.lcec_cauchy_ms,
                cauchy_fast ? "MET" : "MISSED", r.lcec_depth_ms, depth_fast ? "MET" : "MISSED", r.lcec_rotation_deg, r.lcec_translation_cm,
                r.lcec_ok ? "" : " NOT OK");
    if (std::isfinite(r.ceres_best_ms)) std::printf("; Ceres (best) %.1fx slower", r.ceres_best_ms / r.lcec_cauchy_ms);
    std::printf("\n");
    if (!cauchy_fast) missed.push_back(std::string(name) + " Cauchy time");
    if (!depth_fast) missed.push_back(std::string(name) + " DepthWeighted time");
  }
  std::printf("\ntotal wall time %.1f s; load average %s at the end\n", elapsed_ms(run_start, Clock::now()) / 1000.0, load_average().c_str());
  if (missed.empty()) return 0;
  std::string list;
  for (const std::string& goal : missed) list += (list.empty() ? "" : "; ") + goal;
  std::printf("missed goals: %s\n", list.c_str());
  return 1;
}
