#include "lcec/pipeline/quality.hpp"
#include "lcec/pipeline/monitor.hpp"

#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "lcec/alignment/edge_alignment.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/random.hpp"
#include "lcec/core/metrics.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/sim/street.hpp"
#include "test_helpers.hpp"

namespace {

using lcec::test::contains;
using lcec::test::message_of;
using Frames = std::vector<lcec::EdgeFrame<double>>;
using Vec3 = Eigen::Vector3d;
using ScenePoses = std::vector<std::pair<bool, lcec::Isometry3d>>;

constexpr double kDeg = EIGEN_PI / 180.0;

/// Scenes of the synthetic 64-beam street (one camera ray per pixel, as in test_calibrator).
lcec::sim::StreetSequence make_street(int scenes) {
  lcec::sim::StreetOptions options;
  options.scenes = scenes;
  options.supersample = 1;
  return lcec::sim::make_street_sequence(options);
}

/// Three scenes for the quality report.
const lcec::sim::StreetSequence& street() {
  static const lcec::sim::StreetSequence sequence = make_street(3);
  return sequence;
}

/// Six (another street: its length follows the scene count) for the monitor.
const lcec::sim::StreetSequence& longer_street() {
  static const lcec::sim::StreetSequence sequence = make_street(6);
  return sequence;
}

Frames frames_of(const lcec::sim::StreetSequence& sequence, const lcec::PinholeCamerad& camera) {
  Frames frames;
  for (const lcec::sim::SimScene& scene : sequence.scenes) {
    frames.push_back(lcec::prepare_edge_frame(scene.cloud, scene.image, camera, lcec::levelled_edge_view(sequence.T_camera_lidar, 22.5)));
  }
  return frames;
}

Frames frames_for(const lcec::PinholeCamerad& camera) { return frames_of(street(), camera); }

/// Per-scene estimates scattered about `centre` by about `rotation_deg` / `centre_m` per axis.
ScenePoses scattered(const lcec::Isometry3d& centre, std::size_t count, double rotation_deg, double centre_m, std::uint64_t seed) {
  lcec::Random random(seed);
  ScenePoses poses;
  for (std::size_t k = 0; k < count; ++k) {
    Eigen::Matrix<double, 6, 1> xi;
    for (int i = 0; i < 3; ++i) xi(i) = random.normal() * rotation_deg * kDeg;
    for (int i = 3; i < 6; ++i) xi(i) = random.normal() * centre_m;
    // Left perturbation of the rotation, then the camera centre moved by xi.tail.
    const Eigen::Matrix3d R = lcec::so3_exp<double>(xi.head<3>()) * centre.linear();
    const Vec3 C = -centre.linear().transpose() * centre.translation() + xi.tail<3>();
    lcec::Isometry3d T = lcec::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = -R * C;
    poses.emplace_back(true, T);
  }
  return poses;
}

}  // namespace

TEST_CASE("pose_offset: the rotation vector of R_e R_r^T in degrees and the camera-centre difference") {
  const lcec::Isometry3d reference = lcec::sim::default_T_camera_lidar();
  const Vec3 omega(0.01, -0.02, 0.005);  // radians
  const Vec3 dC(0.1, -0.05, 0.02);
  lcec::Isometry3d estimate = lcec::Isometry3d::Identity();
  estimate.linear() = lcec::so3_exp<double>(omega) * reference.linear();
  estimate.translation() = -estimate.linear() * (-reference.linear().transpose() * reference.translation() + dC);
  const lcec::PoseOffset offset = lcec::pose_offset(estimate, reference);
  CHECK((offset.rotation_deg - omega / kDeg).norm() < 1e-9);
  CHECK((offset.centre_m - dC).norm() < 1e-12);
  CHECK(lcec::pose_offset(reference, reference).rotation_deg.norm() < 1e-12);
  CHECK_FALSE(lcec::PoseOffset{}.finite());
}

TEST_CASE("assess_quality: at the truth with agreeing scenes the verdict is reliable and the sigma is their standard error") {
  const lcec::sim::StreetSequence& sequence = street();
  const lcec::Isometry3d& truth = sequence.T_camera_lidar;
  const lcec::EdgeAlignmentOptions edges;
  const lcec::QualityOptions options;
  const ScenePoses poses = scattered(truth, 3, 0.05, 0.01, 7);
  const lcec::QualityReport report = lcec::assess_quality(truth, truth, poses, frames_for(sequence.camera), sequence.camera, edges, options, 1);
  INFO(report.reason);
  CHECK(report.verdict == lcec::Verdict::reliable);
  CHECK(report.independent_estimates == 3);
  REQUIRE(report.scene_edges.size() == 3);
  for (const lcec::PoseOffset& o : report.scene_edges) CHECK(o.finite());
  // On clean synthetic data every check passes with room to spare.
  CHECK(report.edge_shift.rotation_deg.norm() < 0.2);
  CHECK(report.edge_shift.centre_m.norm() < 0.05);
  REQUIRE(report.scene_edge_mean.finite());
  CHECK(report.scene_edge_mean.rotation_deg.norm() < options.max_scene_edge_mean_deg);
  // Each sigma is at least the floor and the PnP estimates' robust RMS offset (1.4826 times the
  // median absolute offset) over sqrt(3), recomputed here.
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<double> magnitudes;
    for (const auto& [ok, pose] : poses) magnitudes.push_back(std::abs(lcec::pose_offset(pose, truth).rotation_deg(axis)));
    std::sort(magnitudes.begin(), magnitudes.end());
    const double pnp = 1.4826 * magnitudes[1] / std::sqrt(3.0);
    CHECK(report.sigma_rotation_deg(axis) >= std::hypot(pnp, options.sigma_floor_rotation_deg) - 1e-12);
    CHECK(report.sigma_rotation_deg(axis) >= options.sigma_floor_rotation_deg);
    CHECK(report.sigma_centre_m(axis) >= options.sigma_floor_centre_m);
  }
}

TEST_CASE("assess_quality: scattered scene estimates or a result the edges move away from are unreliable") {
  const lcec::sim::StreetSequence& sequence = street();
  const lcec::Isometry3d& truth = sequence.T_camera_lidar;
  const lcec::EdgeAlignmentOptions edges;
  const lcec::QualityOptions options;
  SUBCASE("scene estimates 1 deg apart") {
    const lcec::QualityReport report =
        lcec::assess_quality(truth, truth, scattered(truth, 3, 1.0, 0.01, 3), frames_for(sequence.camera), sequence.camera, edges, options, 1);
    CHECK(report.verdict == lcec::Verdict::unreliable);
    CHECK(contains(report.reason, "rotation 1-sigma"));
  }
  SUBCASE("a result 1.5 deg from the edges' minimum, with scene estimates that agree with it") {
    const lcec::Isometry3d wrong = lcec::se3_exp<double>((Eigen::Matrix<double, 6, 1>() << 0, 1.5 * kDeg, 0, 0, 0, 0).finished()) * truth;
    const lcec::QualityReport report =
        lcec::assess_quality(wrong, wrong, scattered(wrong, 3, 0.02, 0.005, 4), frames_for(sequence.camera), sequence.camera, edges, options, 1);
    INFO(report.reason);
    CHECK(report.verdict == lcec::Verdict::unreliable);
    CHECK(contains(report.reason, "edge alignment from the result moved"));
    CHECK(report.edge_shift.rotation_deg.norm() > 0.3);
  }
  SUBCASE("a result 2 deg off in roll, about the optical axis, that each scene refined alone moves back from") {
    const lcec::Isometry3d rolled = lcec::se3_exp<double>((Eigen::Matrix<double, 6, 1>() << 0, 0, 2.0 * kDeg, 0, 0, 0).finished()) * truth;
    // Only this check: every other threshold relaxed.
    lcec::QualityOptions only_mean = options;
    only_mean.max_edge_shift_rotation_deg = only_mean.max_sigma_rotation_deg = only_mean.max_depth_split_centre_m = 100;
    only_mean.max_edge_shift_centre_m = only_mean.max_sigma_centre_m = 100;
    only_mean.min_focal_contrast = -100;
    const lcec::QualityReport alone =
        lcec::assess_quality(rolled, rolled, scattered(rolled, 3, 0.02, 0.005, 4), frames_for(sequence.camera), sequence.camera, edges, only_mean, 1);
    INFO(alone.reason);
    MESSAGE("mean of the scenes' own alignments: " << alone.scene_edge_mean.rotation_deg.transpose() << " deg");
    CHECK(alone.scene_edge_mean.rotation_deg.norm() > options.max_scene_edge_mean_deg);
    CHECK(alone.verdict == lcec::Verdict::unreliable);
    CHECK(contains(alone.reason, "the scenes' own edge alignments moved from the result on average"));
  }
}

TEST_CASE("assess_quality: one scene whose own PnP failed does not make a result the others agree with unreliable") {
  const lcec::sim::StreetSequence& sequence = street();
  const lcec::Isometry3d& truth = sequence.T_camera_lidar;
  const lcec::QualityOptions options;
  // Five PnP estimates within 0.02 deg / 5 mm, then the first moved 0.3 m along the cloud's x.
  ScenePoses poses = scattered(truth, 5, 0.02, 0.005, 11);
  const Vec3 moved = -poses[0].second.linear().transpose() * poses[0].second.translation() + Vec3(0.3, 0, 0);
  poses[0].second.translation() = -poses[0].second.linear() * moved;
  const lcec::QualityReport report =
      lcec::assess_quality(truth, truth, poses, frames_for(sequence.camera), sequence.camera, lcec::EdgeAlignmentOptions{}, options, 1);
  INFO(report.reason);
  REQUIRE(report.scene_pnp[0].finite());
  CHECK(std::abs(report.scene_pnp[0].centre_m.x() - 0.3) < 0.02);  // 0.3 m plus its own scatter
  // The plain RMS over sqrt(5) would be about 0.3 / 5 = 0.06 m, above the 0.05 m threshold.
  int count = 0;
  const auto plain = lcec::detail::standard_error(report.scene_pnp, count);
  REQUIRE(count == 5);
  CHECK(plain.second.x() > options.max_sigma_centre_m);
  const auto robust = lcec::detail::robust_standard_error(report.scene_pnp, count);
  CHECK(robust.second.x() < 0.01);
  CHECK(report.sigma_centre_m.x() < options.max_sigma_centre_m);
  CHECK(report.verdict == lcec::Verdict::reliable);
  // Three of five failed is no outlier: the median follows them and the verdict fails.
  for (std::size_t k = 1; k < 3; ++k) poses[k].second.translation() = -poses[k].second.linear() * moved;
  const lcec::QualityReport most =
      lcec::assess_quality(truth, truth, poses, frames_for(sequence.camera), sequence.camera, lcec::EdgeAlignmentOptions{}, options, 1);
  CHECK(most.verdict == lcec::Verdict::unreliable);
  CHECK(contains(most.reason, "camera-centre 1-sigma"));
}

TEST_CASE("robust_standard_error: 1.4826 times the median absolute offset per axis over sqrt(count); NaN offsets skipped") {
  std::vector<lcec::PoseOffset> offsets(4);
  const double xs[] = {0.1, -0.3, 0.2, 5.0};
  for (std::size_t k = 0; k < 3; ++k) {
    offsets[k].rotation_deg = Vec3(xs[k], 0, 0);
    offsets[k].centre_m = Vec3(0, xs[k], 0);
  }
  int count = 0;
  const auto [rotation, centre] = lcec::detail::robust_standard_error(offsets, count);
  CHECK(count == 3);  // the fourth offset is NaN
  // |0.1|, |0.3|, |0.2|: the median is 0.2.
  CHECK(rotation.x() == doctest::Approx(1.4826 * 0.2 / std::sqrt(3.0)));
  CHECK(centre.y() == doctest::Approx(1.4826 * 0.2 / std::sqrt(3.0)));
  CHECK(rotation.y() == 0.0);
  offsets[3].rotation_deg = Vec3(xs[3], 0, 0);
  offsets[3].centre_m = Vec3(0, xs[3], 0);
  const auto [with_outlier, unused] = lcec::detail::robust_standard_error(offsets, count);
  CHECK(count == 4);
  // Rank 2 of 0.1, 0.2, 0.3, 5.0 is 0.3: the 5.0 outlier moves it one rank, not to its size.
  CHECK(with_outlier.x() == doctest::Approx(1.4826 * 0.3 / 2.0));
  CHECK_FALSE(lcec::detail::robust_standard_error(std::vector<lcec::PoseOffset>(2), count).first.allFinite());
  CHECK(count == 0);
}

/// The pinhole model without the optional with_focal_scale: the intrinsics check is skipped.
struct UnscalablePinhole {
  using scalar = double;
  lcec::PinholeCamerad pinhole;
  int width() const { return pinhole.width(); }
  int height() const { return pinhole.height(); }
  bool project(const Vec3& p, Eigen::Vector2d& uv) const { return pinhole.project(p, uv); }
  bool project(const Vec3& p, Eigen::Vector2d& uv, Eigen::Matrix<double, 2, 3>& J) const { return pinhole.project(p, uv, J); }
  Vec3 unproject(const Eigen::Vector2d& uv) const { return pinhole.unproject(uv); }
  bool in_image(const Eigen::Vector2d& uv) const { return pinhole.in_image(uv); }
};
static_assert(lcec::is_camera_model_v<UnscalablePinhole> && !lcec::has_focal_scale_v<UnscalablePinhole>);
static_assert(lcec::has_focal_scale_v<lcec::PinholeCamerad> && lcec::has_focal_scale_v<lcec::PinholeCameraf>);

TEST_CASE("assess_quality: the intrinsics check flags a focal length 5 % off, which the scenes' spread cannot show") {
  const lcec::sim::StreetSequence& sequence = street();
  const lcec::Isometry3d& truth = sequence.T_camera_lidar;
  const lcec::EdgeAlignmentOptions edges;
  const lcec::QualityOptions options;
  // The cost the check compares: the edge alignment refined from T with the camera given.
  const auto refined_cost = [&](const Frames& frames, const lcec::PinholeCamerad& camera, const lcec::Isometry3d& T) {
    lcec::EdgeAlignmentOptions local = edges;
    local.global_search = false;
    local.tau_schedule_px = options.edge_tau_schedule_px;
    local.schedule_focal_px = 0;  // pixels as given, for every probe
    const lcec::Isometry3d refined = lcec::refine_edge_alignment(frames, camera, T, lcec::detail::camera_centre(T), local);
    return lcec::detail::edge_cost(frames, camera, refined, 0, options.edge_tau_schedule_px.back(), 2);
  };
  SUBCASE("the right camera at the truth: a clear minimum, recomputed here") {
    const Frames frames = frames_for(sequence.camera);
    const lcec::QualityReport report = lcec::assess_quality(truth, truth, scattered(truth, 3, 0.05, 0.01, 7), frames, sequence.camera, edges, options, 2);
    INFO(report.reason);
    CHECK(report.verdict == lcec::Verdict::reliable);
    const double own = refined_cost(frames, sequence.camera, truth);
    const double shorter = refined_cost(frames, sequence.camera.with_focal_scale(0.98), truth);
    const double longer = refined_cost(frames, sequence.camera.with_focal_scale(1.02), truth);
    CHECK(report.focal_contrast == doctest::Approx(std::min(shorter, longer) / own - 1.0).epsilon(1e-9));
    CHECK(report.focal_contrast > 2 * options.min_focal_contrast);
  }
  SUBCASE("fx and fy 5 % long, at the pose the edges settle on with them, and scene estimates that agree") {
    const lcec::PinholeCamerad wrong_camera = sequence.camera.with_focal_scale(1.05);
    const Frames frames = frames_for(wrong_camera);
    lcec::EdgeAlignmentOptions local = edges;
    local.global_search = false;
    const lcec::Isometry3d settled = lcec::refine_edge_alignment(frames, wrong_camera, truth, lcec::detail::camera_centre(truth), local);
    const lcec::QualityReport report = lcec::assess_quality(settled, settled, scattered(settled, 3, 0.05, 0.01, 7), frames, wrong_camera, edges, options, 1);
    INFO(report.reason);
    CHECK(report.verdict == lcec::Verdict::unreliable);
    CHECK(contains(report.reason, "the intrinsics or the pose are wrong"));
    CHECK(report.focal_contrast < options.min_focal_contrast);
  }
  SUBCASE("a camera model that cannot be scaled: the check is skipped, the rest still judges") {
    const UnscalablePinhole camera{sequence.camera};
    const lcec::QualityReport report =
        lcec::assess_quality(truth, truth, scattered(truth, 3, 0.05, 0.01, 7), frames_for(sequence.camera), camera, edges, options, 1);
    INFO(report.reason);
    CHECK(report.verdict == lcec::Verdict::reliable);
    CHECK(std::isnan(report.focal_contrast));
  }
}

TEST_CASE("tangent_from_offset: the left perturbation it gives moves pose_offset by the offset asked for") {
  const lcec::Isometry3d T = lcec::sim::default_T_camera_lidar();
  const lcec::detail::Matrix6d M = lcec::detail::tangent_from_offset(T);
  Eigen::Matrix<double, 6, 1> wanted;  // deg, m
  wanted << 2e-3, -1e-3, 3e-3, 1e-5, 2e-5, -3e-5;
  const lcec::PoseOffset offset = lcec::pose_offset(lcec::perturb_left<double>(T, M * wanted), T);
  Eigen::Matrix<double, 6, 1> measured;
  measured << offset.rotation_deg, offset.centre_m;
  // Second-order terms are ~|delta|^2 ~ 1e-9 of the 1e-3 deg / 1e-5 m offsets.
  CHECK((measured - wanted).norm() < 1e-8);
}

namespace {

using Matrix6d = lcec::detail::Matrix6d;

Matrix6d normal_matrix(lcec::Random& random) {
  Matrix6d A;
  for (int i = 0; i < 36; ++i) A(i) = random.normal();
  return A;
}

lcec::PoseOffset offset_of(const Eigen::Matrix<double, 6, 1>& d) {
  lcec::PoseOffset offset;
  offset.rotation_deg = d.head<3>();
  offset.centre_m = d.tail<3>();
  return offset;
}

}  // namespace

TEST_CASE("information_weighted_error: equal information gives standard_error, a scene weak on an axis does not inflate it") {
  lcec::Random random(3);
  std::vector<lcec::PoseOffset> offsets;
  for (int t = 0; t < 5; ++t) {
    Eigen::Matrix<double, 6, 1> d;
    for (int i = 0; i < 6; ++i) d(i) = 0.1 * random.normal();
    offsets.push_back(offset_of(d));
  }
  const Matrix6d A = normal_matrix(random);
  const Matrix6d shared = A * A.transpose() + Matrix6d::Identity();
  int plain_count = 0;
  const auto [rotation, centre] = lcec::detail::information_weighted_error(offsets, std::vector<Matrix6d>(5, shared));
  const auto [plain_rotation, plain_centre] = lcec::detail::standard_error(offsets, plain_count);
  CHECK(lcec::detail::weighted_offsets(offsets, std::vector<Matrix6d>(5, shared), false).count == 5);
  CHECK(plain_count == 5);
  CHECK((rotation - plain_rotation).norm() < 1e-12);
  CHECK((centre - plain_centre).norm() < 1e-12);

  // A sixth scene 3 deg off about camera x that carries almost no information about that axis.
  Eigen::Matrix<double, 6, 1> far = Eigen::Matrix<double, 6, 1>::Zero();
  far(0) = 3.0;
  offsets.push_back(offset_of(far));
  std::vector<Matrix6d> information(6, Matrix6d::Identity());
  information[5](0, 0) = 1e-4;
  const auto [with_weak, centre_weak] = lcec::detail::information_weighted_error(offsets, information);
  const auto [plain_with_far, centre_far] = lcec::detail::standard_error(offsets, plain_count);
  CHECK(plain_with_far(0) > 0.5);
  CHECK(with_weak(0) < 0.1);
  // The same scene with full information about the axis counts as much as the others.
  information[5](0, 0) = 1.0;
  const auto [with_strong, centre_strong] = lcec::detail::information_weighted_error(offsets, information);
  CHECK(with_strong(0) == doctest::Approx(plain_with_far(0)).epsilon(1e-12));
  // Non-finite offsets or information are skipped; singular total information gives NaN.
  offsets.push_back(lcec::PoseOffset{});
  information.push_back(Matrix6d::Identity());
  CHECK(lcec::detail::weighted_offsets(offsets, information, false).count == 6);
  CHECK(lcec::detail::information_weighted_error(offsets, information).first.allFinite());
  const auto [singular, centre_singular] = lcec::detail::information_weighted_error(offsets, std::vector<Matrix6d>(7, Matrix6d::Zero()));
  CHECK_FALSE(singular.allFinite());
}

TEST_CASE("weighted_offsets, centred: equal information gives the plain mean and the scatter of the mean about it") {
  lcec::Random random(5);
  std::vector<lcec::PoseOffset> offsets;
  constexpr int kCount = 7;
  for (int t = 0; t < kCount; ++t) {
    Eigen::Matrix<double, 6, 1> d;
    for (int i = 0; i < 6; ++i) d(i) = 0.2 + 0.1 * random.normal();
    offsets.push_back(offset_of(d));
  }
  const Matrix6d A = normal_matrix(random);
  const lcec::detail::WeightedOffsets weighted =
      lcec::detail::weighted_offsets(offsets, std::vector<Matrix6d>(kCount, A * A.transpose() + Matrix6d::Identity()), true);
  REQUIRE(weighted.ok);
  CHECK(weighted.count == kCount);
  // Brute force: the plain mean, and sum (d - mean)(d - mean)^T / (k (k - 1)).
  Eigen::Matrix<double, 6, 1> mean = Eigen::Matrix<double, 6, 1>::Zero();
  for (const lcec::PoseOffset& o : offsets) mean += (Eigen::Matrix<double, 6, 1>() << o.rotation_deg, o.centre_m).finished();
  mean /= kCount;
  Matrix6d scatter = Matrix6d::Zero();
  for (const lcec::PoseOffset& o : offsets) {
    const Eigen::Matrix<double, 6, 1> e = (Eigen::Matrix<double, 6, 1>() << o.rotation_deg, o.centre_m).finished() - mean;
    scatter += e * e.transpose();
  }
  scatter /= kCount * (kCount - 1.0);
  CHECK((weighted.mean - mean).norm() < 1e-12);
  CHECK((weighted.covariance - scatter).norm() < 1e-12);
  // One estimate is not enough to centre on.
  CHECK_FALSE(lcec::detail::weighted_offsets({offsets[0]}, {Matrix6d::Identity()}, true).ok);
}

TEST_CASE("information_weighted_error: over trials, its variance matches the spread of the information-weighted mean") {
  // Scenes whose estimates scatter with covariance H_t^-1: the joint (information-weighted)
  // mean then has covariance (sum H_t)^-1, and the sandwich's expected value is exactly that.
  constexpr int kScenes = 12, kTrials = 3000;
  lcec::Random random(11);
  std::vector<Matrix6d> information, scatter;
  for (int t = 0; t < kScenes; ++t) {
    // Precision differing by scene and by axis, with couplings: eigenvalues 0.05 to 50.
    const Matrix6d Q = Eigen::HouseholderQR<Matrix6d>(normal_matrix(random)).householderQ();
    Eigen::Matrix<double, 6, 1> eigen;
    for (int i = 0; i < 6; ++i) eigen(i) = std::pow(10.0, 3.0 * random.uniform() - 1.3);
    information.push_back(Q * eigen.asDiagonal() * Q.transpose());
    scatter.push_back(Q * eigen.cwiseInverse().cwiseSqrt().asDiagonal());  // L with L L^T = H^-1
  }
  Matrix6d total = Matrix6d::Zero();
  for (const Matrix6d& H : information) total += H;
  const Eigen::Matrix<double, 6, 1> expected = total.inverse().diagonal();
  Eigen::Matrix<double, 6, 1> mean_sandwich = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 1> spread = Eigen::Matrix<double, 6, 1>::Zero();
  for (int trial = 0; trial < kTrials; ++trial) {
    std::vector<lcec::PoseOffset> offsets;
    Eigen::Matrix<double, 6, 1> weighted_sum = Eigen::Matrix<double, 6, 1>::Zero();
    for (int t = 0; t < kScenes; ++t) {
      Eigen::Matrix<double, 6, 1> z;
      for (int i = 0; i < 6; ++i) z(i) = random.normal();
      const Eigen::Matrix<double, 6, 1> d = scatter[static_cast<std::size_t>(t)] * z;
      weighted_sum += information[static_cast<std::size_t>(t)] * d;
      offsets.push_back(offset_of(d));
    }
    const Eigen::Matrix<double, 6, 1> joint = total.inverse() * weighted_sum;
    spread += joint.cwiseAbs2();
    const auto [rotation, centre] = lcec::detail::information_weighted_error(offsets, information);
    Eigen::Matrix<double, 6, 1> sigma;
    sigma << rotation, centre;
    mean_sandwich += sigma.cwiseAbs2();
  }
  spread /= kTrials;
  mean_sandwich /= kTrials;
  for (int i = 0; i < 6; ++i) {
    INFO("axis " << i);
    // Monte Carlo error of a variance from 3000 draws is about 2.6 %; 10 % is a clear margin.
    CHECK(spread(i) == doctest::Approx(expected(i)).epsilon(0.1));
    CHECK(mean_sandwich(i) == doctest::Approx(expected(i)).epsilon(0.1));
  }
}

TEST_CASE("assess_quality: the scan lines' gap floors the sigma about the camera's x axis and of its height, which no spread shows") {
  const lcec::EdgeAlignmentOptions edges;
  lcec::QualityOptions without;
  without.scan_line_floor = false;
  // The 64-beam street: lines 0.333 deg apart where the camera looks (the upper block).
  {
    const lcec::sim::StreetSequence& sequence = street();
    const lcec::Isometry3d& truth = sequence.T_camera_lidar;
    const ScenePoses poses = scattered(truth, 3, 0.05, 0.01, 7);
    const lcec::QualityReport floored = lcec::assess_quality(truth, truth, poses, frames_for(sequence.camera), sequence.camera, edges, lcec::QualityOptions{}, 1);
    const lcec::QualityReport plain = lcec::assess_quality(truth, truth, poses, frames_for(sequence.camera), sequence.camera, edges, without, 1);
    CHECK(floored.scan_line_gap_deg == doctest::Approx(10.33 / 31).epsilon(0.03));
    CHECK(plain.scan_line_gap_deg == floored.scan_line_gap_deg);
    const double floor = floored.scan_line_gap_deg / std::sqrt(12.0);
    // The camera looks along the cloud's x axis, nearly level: the floor goes to the rotation
    // about its x axis (the rest within its 1 deg of tilt), and to the camera's height, at
    // the street's ~10 m some 2 cm.
    CHECK(floored.sigma_rotation_deg.x() == doctest::Approx(std::hypot(plain.sigma_rotation_deg.x(), floor)).epsilon(1e-3));
    CHECK((floored.sigma_rotation_deg.tail<2>() - plain.sigma_rotation_deg.tail<2>()).cwiseAbs().maxCoeff() < 1e-3);
    CHECK(floored.sigma_centre_m.z() > std::hypot(plain.sigma_centre_m.z(), 0.01));
    CHECK(floored.sigma_centre_m.z() < std::hypot(plain.sigma_centre_m.z(), 0.05));
    CHECK(floored.sigma_centre_m.head<2>() == plain.sigma_centre_m.head<2>());
    CHECK(floored.verdict == lcec::Verdict::reliable);
  }
  // 16 beams, 2 deg apart: agreeing estimates at the truth are not enough to vouch for the
  // rotation about the camera's x axis (2 / sqrt(12) = 0.58 deg > 0.2).
  {
    lcec::sim::StreetOptions options;
    options.scenes = 3;
    options.supersample = 1;
    options.lidar = lcec::sim::LidarModel::vlp16();
    const lcec::sim::StreetSequence sequence = lcec::sim::make_street_sequence(options);
    const lcec::Isometry3d& truth = sequence.T_camera_lidar;
    const ScenePoses poses = scattered(truth, 3, 0.05, 0.01, 7);
    const lcec::QualityReport floored = lcec::assess_quality(truth, truth, poses, frames_of(sequence, sequence.camera), sequence.camera, edges, lcec::QualityOptions{}, 1);
    CHECK(floored.scan_line_gap_deg == doctest::Approx(2.0).epsilon(0.01));
    CHECK(floored.sigma_rotation_deg.x() >= 2.0 / std::sqrt(12.0) * 0.99);
    CHECK(floored.verdict == lcec::Verdict::unreliable);
    CHECK(contains(floored.reason, "rotation 1-sigma"));
  }
}

TEST_CASE("assess_quality: without two independent estimates it says not enough evidence, and never throws") {
  const lcec::sim::StreetSequence& sequence = street();
  const lcec::Isometry3d& truth = sequence.T_camera_lidar;
  ScenePoses poses = scattered(truth, 3, 0.05, 0.01, 1);
  poses[1].first = poses[2].first = false;
  const lcec::QualityReport one = lcec::assess_quality(truth, truth, poses, Frames{}, sequence.camera, lcec::EdgeAlignmentOptions{}, lcec::QualityOptions{}, 1);
  CHECK(one.verdict == lcec::Verdict::not_enough_evidence);
  CHECK(contains(one.reason, "1 scene(s) gave their own PnP pose"));
  CHECK_FALSE(one.sigma_rotation_deg.allFinite());
  CHECK_FALSE(one.scene_pnp[1].finite());
  const lcec::QualityReport none = lcec::assess_quality(truth, truth, ScenePoses{}, Frames{}, sequence.camera, lcec::EdgeAlignmentOptions{}, lcec::QualityOptions{}, 1);
  CHECK(none.verdict == lcec::Verdict::not_enough_evidence);
}

TEST_CASE("assess_quality: the depth check refines the near and the far half of each scene's edges, and fails when their camera centres differ") {
  const lcec::sim::StreetSequence& sequence = street();
  const lcec::Isometry3d& truth = sequence.T_camera_lidar;
  const lcec::EdgeAlignmentOptions edges;
  lcec::QualityOptions options;
  const Frames frames = frames_for(sequence.camera);
  const ScenePoses poses = scattered(truth, 3, 0.05, 0.01, 7);
  // The twin: split every frame at its median distance from the camera, refine both halves
  // from the truth as the report's local alignments do, and take the far pose from the near.
  lcec::EdgeAlignmentOptions local = edges;
  local.global_search = false;
  local.tau_schedule_px = options.edge_tau_schedule_px;
  local.schedule_focal_px = 0;
  const Vec3 anchor = lcec::detail::camera_centre(truth);
  Frames near_half, far_half;
  for (const lcec::EdgeFrame<double>& frame : frames) {
    std::vector<double> distances;
    for (const Vec3& p : frame.lidar.points_lidar) distances.push_back((p - anchor).norm());
    std::vector<double> sorted = distances;
    std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(sorted.size() / 2), sorted.end());
    const double median = sorted[sorted.size() / 2];
    near_half.push_back(frame);
    far_half.push_back(frame);
    for (Frames* half : {&near_half, &far_half}) {
      half->back().lidar.points_lidar.clear();
      half->back().bins.clear();
    }
    for (std::size_t i = 0; i < distances.size(); ++i) {
      lcec::EdgeFrame<double>& half = distances[i] < median ? near_half.back() : far_half.back();
      half.lidar.points_lidar.push_back(frame.lidar.points_lidar[i]);
      half.bins.push_back(frame.bins[i]);
    }
  }
  const lcec::Isometry3d near_pose = lcec::refine_edge_alignment(near_half, sequence.camera, truth, anchor, local);
  const lcec::Isometry3d far_pose = lcec::refine_edge_alignment(far_half, sequence.camera, truth, anchor, local);
  const lcec::PoseOffset expected = lcec::pose_offset(far_pose, near_pose);

  const lcec::QualityReport report = lcec::assess_quality(truth, truth, poses, frames, sequence.camera, edges, options, 1);
  INFO(report.reason);
  CHECK(report.verdict == lcec::Verdict::reliable);
  REQUIRE(report.depth_split.finite());
  CHECK(report.depth_split.rotation_deg == expected.rotation_deg);
  CHECK(report.depth_split.centre_m == expected.centre_m);
  // At the truth of clean data the halves agree far inside the threshold.
  CHECK(report.depth_split.centre_m.norm() < options.max_depth_split_centre_m / 2);
  // A threshold below their distance fails the verdict and says why; 0 turns the check off.
  options.max_depth_split_centre_m = report.depth_split.centre_m.norm() / 2;
  const lcec::QualityReport strict = lcec::assess_quality(truth, truth, poses, frames, sequence.camera, edges, options, 1);
  CHECK(strict.verdict == lcec::Verdict::unreliable);
  CHECK(contains(strict.reason, "the near and far edges' camera centres differ"));
  options.max_depth_split_centre_m = 0;
  const lcec::QualityReport off = lcec::assess_quality(truth, truth, poses, frames, sequence.camera, edges, options, 1);
  CHECK(off.verdict == lcec::Verdict::reliable);
  CHECK_FALSE(off.depth_split.finite());
}

TEST_CASE("QualityOptions::validate names the field") {
  lcec::QualityOptions options;
  options.max_sigma_rotation_deg = 0;
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { options.validate(); }), "QualityOptions::max_sigma_rotation_deg"));
  options = lcec::QualityOptions{};
  options.max_scene_edge_mean_deg = -1;
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { options.validate(); }), "QualityOptions::max_scene_edge_mean_deg"));
  options = {};
  options.sigma_floor_centre_m = std::nan("");
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { options.validate(); }), "QualityOptions::sigma_floor_centre_m"));
  options = {};
  options.min_independent_estimates = 1;
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { options.validate(); }), "QualityOptions::min_independent_estimates"));
  options = {};
  options.edge_tau_schedule_px = {};
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { options.validate(); }), "QualityOptions::edge_tau_schedule_px"));
  options = {};
  options.focal_probe_scale = 0;
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { options.validate(); }), "QualityOptions::focal_probe_scale"));
  options = {};
  options.max_depth_split_centre_m = -0.1;
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { options.validate(); }), "QualityOptions::max_depth_split_centre_m"));
  CHECK_NOTHROW(lcec::QualityOptions{}.validate());
}

TEST_CASE("MiscalibrationMonitor: calibrated at the truth, drifted 1 deg / 10 cm off, and nothing to say before min_frames") {
  const lcec::sim::StreetSequence& sequence = longer_street();
  const lcec::Isometry3d& truth = sequence.T_camera_lidar;
  lcec::MiscalibrationMonitor<double> monitor(sequence.camera, truth);
  CHECK(monitor.decision().decision == lcec::MonitorDecision::not_enough_evidence);
  CHECK(contains(monitor.decision().reason, "0 usable frame(s)"));
  for (std::size_t t = 0; t < sequence.scenes.size(); ++t) {
    const lcec::MonitorReport report = monitor.push(sequence.scenes[t].cloud, sequence.scenes[t].image);
    INFO("frame " << t << ": " << report.reason << " " << report.note);
    CHECK(report.used);
    CHECK(report.decision == (static_cast<int>(t) + 1 < monitor.options().min_frames ? lcec::MonitorDecision::not_enough_evidence
                                                                                      : lcec::MonitorDecision::calibrated));
  }
  // The same frames against an extrinsic 1 deg / 10 cm off: drifted, and the window's joint
  // alignment corrects most of the rotation's drift along it (measured: 1.10 of it, 0.14 deg
  // from the way back; the mean of the single frames' offsets came back only 0.31 of it).
  lcec::Random random(11);
  const lcec::Isometry3d wrong = lcec::perturbed_pose(truth, 1.0, 0.1, random);
  monitor.set_extrinsic(wrong);
  CHECK(monitor.decision().frames_in_window == 0);
  lcec::MonitorReport last;
  for (const lcec::sim::SimScene& scene : sequence.scenes) last = monitor.push(scene.cloud, scene.image);
  INFO(last.reason);
  CHECK(last.decision == lcec::MonitorDecision::drifted);
  const lcec::PoseOffset back = lcec::pose_offset(truth, wrong);
  CHECK(last.window_offset.rotation_deg.dot(back.rotation_deg) > 0.7 * back.rotation_deg.squaredNorm());
  CHECK((last.window_offset.rotation_deg - back.rotation_deg).norm() < 0.5);
}

TEST_CASE("MiscalibrationMonitor: a knock mid-stream is seen by the window's newer half while the older frames hold the whole window back") {
  // A street of 12 scenes: 10 fill the default window at the truth, then the camera is
  // knocked by 1 deg / 10 cm (the clouds move by Delta = knocked^-1 truth, so that the truth
  // sees them as the knocked extrinsic would).
  static const lcec::sim::StreetSequence sequence = make_street(12);
  const lcec::Isometry3d& truth = sequence.T_camera_lidar;
  lcec::MiscalibrationMonitor<double> monitor(sequence.camera, truth);
  const int window = monitor.options().window;
  lcec::MonitorReport report;
  for (int t = 0; t < window; ++t) report = monitor.push(sequence.scenes[static_cast<std::size_t>(t)].cloud, sequence.scenes[static_cast<std::size_t>(t)].image);
  INFO(report.reason);
  REQUIRE(report.decision == lcec::MonitorDecision::calibrated);
  CHECK(report.recent_offset.finite());
  CHECK(contains(report.reason, "newer half"));
  lcec::Random random(11);
  const lcec::Isometry3d knocked = lcec::perturbed_pose(truth, 1.0, 0.1, random);
  const lcec::Isometry3f delta = (knocked.inverse() * truth).cast<float>();
  int knocked_frames = 0;
  while (knocked_frames < window) {
    const lcec::sim::SimScene& scene = sequence.scenes[static_cast<std::size_t>(window + knocked_frames) % sequence.scenes.size()];
    std::vector<lcec::PointXYZI> moved = scene.cloud;
    for (lcec::PointXYZI& p : moved) {
      const Eigen::Vector3f q = delta * Eigen::Vector3f(p.x, p.y, p.z);
      p.x = q.x();
      p.y = q.y();
      p.z = q.z();
    }
    report = monitor.push(moved, scene.image);
    ++knocked_frames;
    if (report.decision == lcec::MonitorDecision::drifted) break;
  }
  // Measured: drifted at the 3rd knocked frame, the newer half's joint offset 1.10 deg, the
  // whole window's 0.03 deg (its 7 calibrated frames hold it at the truth).
  INFO(report.reason);
  CHECK(report.decision == lcec::MonitorDecision::drifted);
  CHECK(knocked_frames <= window / 2);
  CHECK(report.recent_offset.rotation_deg.norm() > monitor.options().drift_rotation_deg);
  CHECK(report.window_offset.rotation_deg.norm() < monitor.options().drift_rotation_deg);
}

TEST_CASE("MiscalibrationMonitor: a camera model of another type is watched through its pinhole view, here the camera itself") {
  // The forwarding model's view is the undistorted KITTI-like camera itself (81 deg wide, under
  // the view's 100 deg cap): the monitor must see the frames as the pinhole monitor does.
  const lcec::sim::StreetSequence& sequence = longer_street();
  lcec::Random random(11);
  const lcec::Isometry3d wrong = lcec::perturbed_pose(sequence.T_camera_lidar, 1.0, 0.1, random);
  lcec::MiscalibrationMonitor<double> pinhole(sequence.camera, wrong);
  lcec::MiscalibrationMonitor<double, lcec::test::OwnCamera> own(lcec::test::OwnCamera{sequence.camera}, wrong);
  CHECK(own.edge_camera().fx() == doctest::Approx(sequence.camera.fx()).epsilon(1e-12));
  CHECK(own.edge_camera().cx() == doctest::Approx(sequence.camera.cx()).epsilon(1e-12));
  CHECK(own.edge_camera().width() == sequence.camera.width());
  CHECK(own.edge_camera().height() == sequence.camera.height());
  lcec::MonitorReport a, b;
  for (const lcec::sim::SimScene& scene : sequence.scenes) {
    a = pinhole.push(scene.cloud, scene.image);
    b = own.push(scene.cloud, scene.image);
    REQUIRE(a.used == b.used);
    CHECK((a.offset.rotation_deg - b.offset.rotation_deg).norm() < 1e-3);
    CHECK((a.offset.centre_m - b.offset.centre_m).norm() < 1e-4);
  }
  CHECK(b.decision == lcec::MonitorDecision::drifted);
  CHECK(b.decision == a.decision);
  // The model's own image size is what push() checks.
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { own.push(sequence.scenes[0].cloud, lcec::Image<lcec::Rgb8>(100, 50)); }), "the image is 100x50"));
}

TEST_CASE("MiscalibrationMonitor: bad input names the input") {
  const lcec::sim::StreetSequence& sequence = longer_street();
  lcec::Isometry3d nan = sequence.T_camera_lidar;
  nan(0, 3) = std::nan("");
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::MiscalibrationMonitor<double>(sequence.camera, nan); }), "T_camera_lidar must be finite"));
  lcec::MiscalibrationMonitor<double> monitor(sequence.camera, sequence.T_camera_lidar);
  const std::vector<lcec::PointXYZI> empty;
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { monitor.push(empty, sequence.scenes[0].image); }), "the cloud is empty"));
  std::vector<lcec::PointXYZI> bad = sequence.scenes[0].cloud;
  bad[5].x = std::nanf("");
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { monitor.push(bad, sequence.scenes[0].image); }), "cloud point 5"));
  const lcec::Image<lcec::Rgb8> small(100, 50);
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { monitor.push(sequence.scenes[0].cloud, small); }), "the image is 100x50"));
  lcec::MonitorOptions options;
  options.min_frames = 1;
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { options.validate(); }), "MonitorOptions::min_frames"));
  // A frame without edges is skipped with a note, not an error.
  const lcec::MonitorReport report = monitor.push(std::vector<lcec::PointXYZI>{{10.0f, 0.0f, 0.0f, 0.5f}}, sequence.scenes[0].image);
  CHECK_FALSE(report.used);
  CHECK(contains(report.note, "fewer than MonitorOptions::min_edge_points"));
}
