#include "lcec/pose/multi_scene.hpp"

#include <doctest/doctest.h>

#include <algorithm>
#include <vector>

#include "lcec/core/metrics.hpp"
#include "lcec/sim/correspondences.hpp"

namespace {

const lcec::PinholeCamerad kCamera(721.5377, 721.5377, 609.5593, 172.854, 1242, 375);

lcec::Isometry3d truth() {
  lcec::Isometry3d T = lcec::Isometry3d::Identity();
  T.linear() << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  T.linear() = T.linear() * Eigen::AngleAxisd(0.02, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
  T.translation() = Eigen::Vector3d(0.06, -0.08, -0.27);
  return T;
}

// One scene of `count` correspondences in one view, from the sim generator.
lcec::SceneCorrespondences<double> make_scene(int count, double outlier_ratio, double noise_px, std::uint64_t seed) {
  lcec::sim::CorrespondenceOptions options;
  options.count = count;
  options.outlier_ratio = outlier_ratio;
  options.noise_px = noise_px;
  options.seed = seed;
  const auto set = lcec::sim::make_correspondences(kCamera, truth(), options);
  lcec::SceneCorrespondences<double> scene;
  scene.points_lidar = set.points_lidar;
  scene.pixels = set.pixels;
  for (const auto& p : set.points_lidar) scene.depths.push_back((truth() * p).z());
  scene.views.assign(set.points_lidar.size(), 0);
  scene.view_depth_ranges = {{options.min_depth, options.max_depth}};
  return scene;
}

double combined_error(const lcec::Isometry3d& T) {
  const auto e = lcec::calibration_error(T, truth());
  return e.rotation_deg + 10 * e.translation_m;  // 0.1 deg ~ 1 cm
}

}  // namespace

TEST_CASE("five scenes with different outlier rates: the joint estimate beats the best single scene") {
  const double outlier_rates[] = {0.1, 0.3, 0.5, 0.6, 0.7};
  int joint_wins = 0;
  std::vector<double> joint_errors, best_single_errors;
  for (std::uint64_t seed = 0; seed < 10; ++seed) {
    std::vector<lcec::SceneCorrespondences<double>> scenes;
    for (int t = 0; t < 5; ++t) scenes.push_back(make_scene(120, outlier_rates[t], 2.0, 100 * seed + static_cast<std::uint64_t>(t)));
    lcec::MultiSceneOptions options;
    options.pnp.ransac.max_error = 6.0;
    options.num_threads = 2;
    const auto result = lcec::solve_multi_scene(scenes, kCamera, options);
    REQUIRE(result.ok());
    double best_single = 1e9;
    for (const auto& scene : result.scenes) {
      REQUIRE(scene.ok());
      best_single = std::min(best_single, combined_error(scene.T_camera_lidar));
    }
    const double joint = combined_error(result.T_camera_lidar);
    joint_errors.push_back(joint);
    best_single_errors.push_back(best_single);
    joint_wins += joint < best_single;
  }
  std::sort(joint_errors.begin(), joint_errors.end());
  std::sort(best_single_errors.begin(), best_single_errors.end());
  MESSAGE("median combined error (deg + 10 m): joint " << joint_errors[5] << ", best single scene " << best_single_errors[5] << "; joint wins "
                                                       << joint_wins << "/10");
  // "Best single scene" is picked afterwards with the truth, a biased opponent: even least
  // squares on all true inliers (an oracle) beats it in only ~7 of these 10 draws, with a
  // median of 0.10. Measured here: median 0.104 joint vs 0.138, 7/10 wins.
  CHECK(joint_wins >= 6);
  CHECK(joint_errors[5] < 0.85 * best_single_errors[5]);
  CHECK(joint_errors.back() < 0.25);
}

TEST_CASE("Eq. (9): reliable subsets follow the correspondence counts") {
  std::vector<lcec::SceneCorrespondences<double>> scenes{make_scene(300, 0.2, 1.0, 1), make_scene(100, 0.2, 1.0, 2),
                                                         make_scene(50, 0.2, 1.0, 3)};
  lcec::MultiSceneOptions options;
  options.pnp.ransac.max_error = 4.0;
  options.q_max_per_scene = 2.0;  // Q_max = 6 subsets over 3 scenes
  options.s_max = 3;
  const auto result = lcec::solve_multi_scene(scenes, kCamera, options);
  REQUIRE(result.ok());
  CHECK(result.correspondences == std::vector<int>{300, 100, 50});
  // s_t = min(ceil(6 q_t / 450), s_max, hypotheses found): 4 -> 3, 1.33 -> 2, 0.67 -> 1
  for (std::size_t t = 0; t < 3; ++t) {
    const int hypotheses = static_cast<int>(result.scenes[t].hypotheses.size());
    const int expected[] = {3, 2, 1};
    CHECK(result.subsets_used[t] == std::min(expected[t], hypotheses));
    // |S_t| is at least the best hypothesis' inliers and at most the scene
    CHECK(result.reliable_correspondences[t] >= static_cast<int>(result.scenes[t].hypotheses.front().inliers.size()));
    CHECK(result.reliable_correspondences[t] <= result.correspondences[t]);
  }
}

TEST_CASE("hypotheses are ranked by total G and are distinct") {
  const auto scene = make_scene(200, 0.5, 2.0, 9);
  lcec::MultiSceneOptions options;
  options.hypotheses_per_scene = 6;
  const auto pose = lcec::solve_scene_pose(scene, kCamera, options);
  REQUIRE(pose.ok());
  REQUIRE(!pose.hypotheses.empty());
  for (std::size_t k = 1; k < pose.hypotheses.size(); ++k) {
    CHECK(pose.hypotheses[k - 1].total_cost <= pose.hypotheses[k].total_cost);
    CHECK(pose.hypotheses[k - 1].inliers != pose.hypotheses[k].inliers);
  }
  CHECK(pose.depth_factors.size() == scene.size());
  for (double f : pose.depth_factors) {
    CHECK(f >= std::exp(1.0) - 1 - 1e-12);
    CHECK(f <= std::exp(1.0) + 1e-12);
  }
  CHECK(combined_error(pose.T_camera_lidar) < 0.5);  // one scene, 100 inliers at 2 px: measured 0.32
}

TEST_CASE("the result is bit-identical at 1 and 2 threads") {
  std::vector<lcec::SceneCorrespondences<double>> scenes;
  for (int t = 0; t < 4; ++t) scenes.push_back(make_scene(150, 0.4, 1.5, 50 + static_cast<std::uint64_t>(t)));
  lcec::MultiSceneOptions options;
  options.num_threads = 1;
  const auto one = lcec::solve_multi_scene(scenes, kCamera, options);
  options.num_threads = 2;
  const auto two = lcec::solve_multi_scene(scenes, kCamera, options);
  REQUIRE(one.ok());
  CHECK(one.T_camera_lidar.matrix() == two.T_camera_lidar.matrix());
  CHECK(one.reliable_correspondences == two.reliable_correspondences);
}

TEST_CASE("a scene without consensus is reported and the others still calibrate") {
  std::vector<lcec::SceneCorrespondences<double>> scenes{make_scene(150, 0.3, 1.0, 5), make_scene(150, 1.0, 1.0, 6)};
  lcec::MultiSceneOptions options;
  options.pnp.ransac.max_error = 2.0;
  options.pnp.ransac.max_iterations = 500;
  const auto result = lcec::solve_multi_scene(scenes, kCamera, options);
  REQUIRE(result.ok());
  CHECK_FALSE(result.scenes[1].ok());
  CHECK(result.scenes[1].reason.find("no consensus") != std::string::npos);
  CHECK(result.subsets_used[1] == 0);
  CHECK(combined_error(result.T_camera_lidar) < 0.2);

  std::vector<lcec::SceneCorrespondences<double>> hopeless{make_scene(100, 1.0, 1.0, 7)};
  const auto none = lcec::solve_multi_scene(hopeless, kCamera, options);
  CHECK_FALSE(none.ok());
  CHECK(none.reason.find("no scene gave a pose") != std::string::npos);
  CHECK_FALSE(lcec::solve_multi_scene(std::vector<lcec::SceneCorrespondences<double>>{}, kCamera, options).ok());
}

TEST_CASE("extra residual terms join the refinement") {
  std::vector<lcec::SceneCorrespondences<double>> scenes{make_scene(150, 0.2, 1.0, 11)};
  lcec::MultiSceneOptions options;
  const auto plain = lcec::solve_multi_scene(scenes, kCamera, options);
  // An empty vector of terms changes nothing; a clean extra scene changes the answer.
  const std::vector<lcec::ReprojectionTerm<double>> none;
  const auto with_none = lcec::solve_multi_scene(scenes, kCamera, options, none);
  REQUIRE(plain.ok());
  REQUIRE(with_none.ok());
  CHECK(plain.T_camera_lidar.matrix() == with_none.T_camera_lidar.matrix());
  const auto clean = make_scene(2000, 0.0, 0.3, 12);
  const std::vector<lcec::ReprojectionTerm<double>> extra{lcec::ReprojectionTerm<double>(kCamera, clean.points_lidar, clean.pixels)};
  const auto with_extra = lcec::solve_multi_scene(scenes, kCamera, options, extra);
  REQUIRE(with_extra.ok());
  CHECK(combined_error(with_extra.T_camera_lidar) < combined_error(plain.T_camera_lidar));
}

TEST_CASE("inconsistent sizes throw naming the field") {
  auto scene = make_scene(20, 0.0, 1.0, 1);
  scene.depths.pop_back();
  CHECK_THROWS_WITH_AS(lcec::solve_scene_pose(scene, kCamera), doctest::Contains("scene.depths has 19"), lcec::InvalidArgument);
  scene = make_scene(20, 0.0, 1.0, 1);
  scene.views[4] = 3;
  CHECK_THROWS_WITH_AS(lcec::solve_multi_scene(std::vector<lcec::SceneCorrespondences<double>>{scene}, kCamera),
                       doctest::Contains("scenes[0].views[4] = 3"), lcec::InvalidArgument);
}

namespace {

lcec::SceneCorrespondences<float> in_float(const lcec::SceneCorrespondences<double>& scene) {
  lcec::SceneCorrespondences<float> out;
  for (const auto& p : scene.points_lidar) out.points_lidar.push_back(p.cast<float>());
  for (const auto& q : scene.pixels) out.pixels.push_back(q.cast<float>());
  for (double d : scene.depths) out.depths.push_back(static_cast<float>(d));
  out.views = scene.views;
  for (const auto& range : scene.view_depth_ranges) out.view_depth_ranges.emplace_back(static_cast<float>(range.first), static_cast<float>(range.second));
  return out;
}

}  // namespace

TEST_CASE("float: five scenes give the double joint estimate") {
  const double outlier_rates[] = {0.1, 0.3, 0.5, 0.6, 0.7};
  const lcec::PinholeCamera<float> camera = kCamera.cast<float>();
  double worst_apart = 0, worst_error = 0;
  for (std::uint64_t seed = 0; seed < 5; ++seed) {
    std::vector<lcec::SceneCorrespondences<double>> scenes;
    std::vector<lcec::SceneCorrespondences<float>> scenes_f;
    for (int t = 0; t < 5; ++t) {
      scenes.push_back(make_scene(120, outlier_rates[t], 2.0, 100 * seed + static_cast<std::uint64_t>(t)));
      scenes_f.push_back(in_float(scenes.back()));
    }
    lcec::MultiSceneOptions options;
    options.pnp.ransac.max_error = 6.0;
    const auto result_d = lcec::solve_multi_scene(scenes, kCamera, options);
    const auto result_f = lcec::solve_multi_scene(scenes_f, camera, options);
    CAPTURE(seed);
    REQUIRE(result_d.ok());
    REQUIRE_MESSAGE(result_f.ok(), result_f.reason);
    const lcec::Isometry3d T_f = result_f.T_camera_lidar.cast<double>();
    worst_apart = std::max(worst_apart, lcec::calibration_error(T_f, result_d.T_camera_lidar).rotation_deg +
                                            10 * lcec::calibration_error(T_f, result_d.T_camera_lidar).translation_m);
    worst_error = std::max(worst_error, combined_error(T_f));
  }
  MESSAGE("worst of 5 (deg + 10 x m): " << worst_error << " from the truth, " << worst_apart << " from double");
  CHECK(worst_error < 0.25);  // the double case's bound above
  CHECK(worst_apart < 0.02);
}
