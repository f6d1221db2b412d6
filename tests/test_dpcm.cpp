#include "lcec/matching/dpcm.hpp"

#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/image.hpp"
#include "lcec/core/metrics.hpp"
#include "lcec/core/point_traits.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/pose/multi_scene.hpp"
#include "lcec/projection/layout.hpp"
#include "synthetic_scene.hpp"
#include "test_helpers.hpp"

namespace {

using lcec::test::contains;
using lcec::test::message_of;

/// The scene of tests/synthetic_scene.hpp with its defaults: six rectangles (A-F) in front of
/// a background plane at 30 m, a dense LiDAR (azimuth -45..45 deg in 0.08 deg steps,
/// elevation -15..10 deg in 0.1 deg steps) and a 640x400 camera 0.27 m ahead of it.
const lcec::test::SyntheticScene& scene() {
  static const lcec::test::SyntheticScene s;
  return s;
}

const lcec::PinholeCamerad kCamera = scene().camera;

const std::vector<lcec::PointXYZI>& lidar_cloud() {
  static const std::vector<lcec::PointXYZI> cloud = scene().lidar_cloud();
  return cloud;
}

/// Ground truth: a small offset and a 0.5 deg rotation after the front-facing rotation.
lcec::Isometry3<double> true_pose() { return scene().T_camera_lidar; }

using lcec::test::CameraRender;

const CameraRender& camera_render() {
  static const CameraRender render = scene().render_camera();
  return render;
}

/// Reprojection error (pixels) of a correspondence under the true pose; +inf when not imaged.
double reprojection_error(const lcec::Correspondence<double>& c) {
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  if (!kCamera.project(true_pose() * c.point_lidar, uv)) return std::numeric_limits<double>::infinity();
  return (uv - c.pixel).norm();
}

/// How many correspondences of `pathway` reproject within `tolerance_px` of their pixel
/// under the true pose; `total` gets how many there are.
int correct_count(const std::vector<lcec::Correspondence<double>>& list, lcec::Pathway pathway, int* total, double tolerance_px = 2.0) {
  int correct = 0;
  *total = 0;
  for (const auto& c : list) {
    if (c.pathway != pathway) continue;
    ++*total;
    if (reprojection_error(c) <= tolerance_px) ++correct;
  }
  return correct;
}

const lcec::DpcmResult<double>& textural_result() {
  static const lcec::DpcmResult<double> result =
      lcec::dual_path_matching(lidar_cloud(), camera_render().image, kCamera, {true_pose()}, {});
  return result;
}

}  // namespace

TEST_CASE("DPCM at the true view: the textural pathway finds correct correspondences") {
  const auto& cloud = lidar_cloud();
  REQUIRE(cloud.size() < 300000);
  const auto& result = textural_result();
  int total = 0;
  const int correct = correct_count(result.correspondences, lcec::Pathway::textural, &total);
  MESSAGE("cloud " << cloud.size() << " points; " << result.correspondences.size() << " correspondences, " << correct
                   << " within 2 px; view: " << result.views.at(0).virtual_masks << " virtual / " << result.views.at(0).camera_masks
                   << " camera masks, " << result.views.at(0).mask_pairs.size() << " pairs, " << result.views.at(0).virtual_corners
                   << " virtual corners (" << result.views.at(0).untraced_corners << " untraced)");
  // Measured (dpcm.hpp defaults of 2026-12-14 21:34): 79 correspondences, 76 within 2 px
  // (the misses: camera polygon vertices 2-3 px off the corner, and a notch where the
  // 0.5 deg-tilted edge of A steps a pixel).
  CHECK(result.correspondences.size() >= 12);
  CHECK(total == static_cast<int>(result.correspondences.size()));
  CHECK(correct >= 0.9 * total);
  CHECK_FALSE(result.spatial_pathway);
  CHECK(contains(result.note, "spatial"));
  REQUIRE(result.views.size() == 1);
  CHECK(result.views[0].pathway == lcec::Pathway::textural);
  CHECK(result.views[0].correspondences == static_cast<int>(result.correspondences.size()));
  const double trace_radius = lcec::DpcmOptions{}.corners.trace_radius_px;
  for (const auto& c : result.correspondences) {
    REQUIRE(c.point_index >= 0);
    REQUIRE(c.point_index < static_cast<int>(cloud.size()));
    const lcec::PointXYZI& p = cloud[static_cast<std::size_t>(c.point_index)];
    CHECK(c.point_lidar == Eigen::Vector3d(p.x, p.y, p.z));
    CHECK(c.view == 0);
    CHECK(c.pathway == lcec::Pathway::textural);
    CHECK(c.depth > 0);
    CHECK(c.depth == doctest::Approx((true_pose() * c.point_lidar).z()));
    CHECK(std::isfinite(c.cost));
    // The point was traced within trace_radius_px of its virtual corner (+ the pixel rounding).
    Eigen::Vector2d uv = Eigen::Vector2d::Zero();
    REQUIRE(kCamera.project(true_pose() * c.point_lidar, uv));
    CHECK((uv - c.virtual_pixel.cast<double>()).norm() <= trace_radius + 1.0);
  }
  const auto scene = result.scene_correspondences();
  CHECK(scene.size() == result.correspondences.size());
  CHECK(scene.view_depth_ranges.size() == 1);
  CHECK_NOTHROW(scene.validate("scene"));
}

TEST_CASE("DPCM with a depth estimator: the spatial pathway runs after the textural one") {
  // At full size the virtual masks' corners sit within 2 px of the camera's; at the default
  // half size (GraphSegmenterOptions::lidar_downsample) their sides move in 2-px steps.
  int lidar_downsample = 0;
  double within_2px_share = 0;
  SUBCASE("LiDAR views at full size") {
    lidar_downsample = 1;
    within_2px_share = 0.9;
  }
  SUBCASE("LiDAR views at the default half size") {
    lidar_downsample = lcec::GraphSegmenterOptions{}.lidar_downsample;
    within_2px_share = 0.8;
  }
  CAPTURE(lidar_downsample);
  lcec::GraphSegmenter segmenter;
  segmenter.options.lidar_downsample = lidar_downsample;
  const CameraRender& render = camera_render();
  int estimator_calls = 0;
  const auto estimator = [&](const lcec::Image<lcec::Rgb8>& rgb) {
    ++estimator_calls;
    CHECK(rgb.width() == kCamera.width());
    return render.depth;  // the true camera-frame depth, metres
  };
  const auto result =
      lcec::dual_path_matching(lidar_cloud(), render.image, kCamera, {true_pose()}, {true_pose()}, segmenter, estimator);
  CHECK(estimator_calls == 1);
  CHECK(result.spatial_pathway);
  CHECK(result.note.empty());
  REQUIRE(result.views.size() == 2);
  CHECK(result.views[0].pathway == lcec::Pathway::textural);
  CHECK(result.views[1].pathway == lcec::Pathway::spatial);
  CHECK(result.views[1].T_virtual_lidar.matrix() == true_pose().matrix());
  int textural = 0, spatial = 0, spatial_total = 0;
  const int textural_correct = correct_count(result.correspondences, lcec::Pathway::textural, &textural);
  const int spatial_correct = correct_count(result.correspondences, lcec::Pathway::spatial, &spatial);
  const int spatial_near = correct_count(result.correspondences, lcec::Pathway::spatial, &spatial_total, 5.0);
  MESSAGE("textural " << textural << " (" << textural_correct << " within 2 px), spatial " << spatial << " (" << spatial_correct
                      << " within 2 px, " << spatial_near << " within 5 px); spatial view: " << result.views[1].virtual_masks
                      << " virtual / " << result.views[1].camera_masks << " camera masks, " << result.views[1].mask_pairs.size()
                      << " pairs");
  // The textural pathway is unchanged by the depth estimator.
  if (lidar_downsample == lcec::GraphSegmenterOptions{}.lidar_downsample) {
    CHECK(textural == static_cast<int>(textural_result().correspondences.size()));
    int alone = 0;
    CHECK(textural_correct == correct_count(textural_result().correspondences, lcec::Pathway::textural, &alone));
  }
  CHECK(result.views[0].correspondences == textural);
  CHECK(result.views[1].correspondences == spatial);
  // Measured (dpcm.hpp defaults of 2026-12-14 21:34): 74 spatial correspondences, 70 within
  // 2 px, all 74 within 5 px; at half size (2026-12-24) 50, 42 within 2 px, all within 5 px,
  // the pose below 0.04 deg / 0.007 m. (This ground-less scene still gets a "ground" from
  // fit_ground_plane — an 8 deg-tilted plane through the rectangles and the background, 15.9k
  // inliers — so the depth view lacks a 0.3 m band across each; it costs little here.)
  CHECK(spatial >= 12);
  CHECK(spatial_correct >= within_2px_share * spatial);
  CHECK(spatial_near >= 0.95 * spatial);
  for (const auto& c : result.correspondences) {
    CHECK(c.view == (c.pathway == lcec::Pathway::textural ? 0 : 1));
    CHECK(c.depth > 0);
    CHECK(std::isfinite(c.cost));
  }
  // Textural correspondences come first, then spatial ones (views in order).
  CHECK(std::is_partitioned(result.correspondences.begin(), result.correspondences.end(),
                            [](const lcec::Correspondence<double>& c) { return c.pathway == lcec::Pathway::textural; }));
  const auto scene = result.scene_correspondences();
  CHECK(scene.size() == result.correspondences.size());
  CHECK(scene.view_depth_ranges.size() == 2);
  CHECK_NOTHROW(scene.validate("scene"));

  // The spatial correspondences on their own, as one view.
  lcec::SceneCorrespondences<double> spatial_scene;
  spatial_scene.view_depth_ranges = {result.views[1].depth_range};
  for (const auto& c : result.correspondences) {
    if (c.pathway != lcec::Pathway::spatial) continue;
    spatial_scene.points_lidar.push_back(c.point_lidar);
    spatial_scene.pixels.push_back(c.pixel);
    spatial_scene.depths.push_back(c.depth);
    spatial_scene.views.push_back(0);
  }
  const auto pose = lcec::solve_scene_pose(spatial_scene, kCamera);
  REQUIRE_MESSAGE(pose.ok(), pose.reason);
  const auto error = lcec::calibration_error(pose.T_camera_lidar, true_pose());
  MESSAGE("pose from the spatial correspondences: " << error.rotation_deg << " deg, " << error.translation_m << " m");
  CHECK(error.rotation_deg < 0.2);
  CHECK(error.translation_m < 0.05);
}

TEST_CASE("DPCM gives the same result at any thread count") {
  const lcec::Isometry3<double> T = true_pose();
  const Eigen::Vector3d centre = lcec::camera_centre_in_lidar(T);
  const std::vector<lcec::Isometry3<double>> views = {T, lcec::place_camera_centre(T, Eigen::Vector3d(centre + 0.3 * Eigen::Vector3d::UnitX())),
                                                      lcec::place_camera_centre(T, Eigen::Vector3d(centre + 0.3 * Eigen::Vector3d::UnitY()))};
  const auto run = [&](int threads) {
    lcec::DpcmOptions options;
    options.num_threads = threads;
    return lcec::dual_path_matching(lidar_cloud(), camera_render().image, kCamera, views, {}, lcec::GraphSegmenter{}, lcec::NoDepthEstimator{},
                                    options);
  };
  const auto one = run(1);
  const auto two = run(2);
  REQUIRE(one.views.size() == 3);
  REQUIRE(two.views.size() == 3);
  for (std::size_t v = 0; v < 3; ++v) {
    CAPTURE(v);
    CHECK(one.views[v].correspondences > 0);  // every view gives something
    CHECK(one.views[v].correspondences == two.views[v].correspondences);
    CHECK(one.views[v].virtual_masks == two.views[v].virtual_masks);
    CHECK(one.views[v].mask_pairs.size() == two.views[v].mask_pairs.size());
    CHECK(one.views[v].length_scale == two.views[v].length_scale);
    CHECK(one.views[v].virtual_corners == two.views[v].virtual_corners);
    CHECK(one.views[v].untraced_corners == two.views[v].untraced_corners);
    CHECK(one.views[v].depth_range == two.views[v].depth_range);
    CHECK(one.views[v].T_virtual_lidar.matrix() == views[v].matrix());
  }
  MESSAGE("per view: " << one.views[0].correspondences << ", " << one.views[1].correspondences << ", " << one.views[2].correspondences);
  REQUIRE(one.correspondences.size() == two.correspondences.size());
  for (std::size_t i = 0; i < one.correspondences.size(); ++i) {
    const auto& a = one.correspondences[i];
    const auto& b = two.correspondences[i];
    CAPTURE(i);
    CHECK(a.point_index == b.point_index);
    CHECK(a.view == b.view);
    CHECK(a.pathway == b.pathway);
    CHECK(a.point_lidar == b.point_lidar);
    CHECK(a.pixel == b.pixel);
    CHECK(a.virtual_pixel == b.virtual_pixel);
    CHECK(a.depth == b.depth);
    CHECK(a.cost == b.cost);
  }
  // Correspondences are merged in view order.
  CHECK(std::is_sorted(one.correspondences.begin(), one.correspondences.end(),
                       [](const lcec::Correspondence<double>& x, const lcec::Correspondence<double>& y) { return x.view < y.view; }));
}

TEST_CASE("the textural correspondences of the true view give back the pose") {
  const auto scene = textural_result().scene_correspondences();
  REQUIRE(scene.size() >= 12);
  const auto pose = lcec::solve_scene_pose(scene, kCamera);
  REQUIRE_MESSAGE(pose.ok(), pose.reason);
  const auto error = lcec::calibration_error(pose.T_camera_lidar, true_pose());
  MESSAGE("pose error " << error.rotation_deg << " deg, " << error.translation_m << " m");
  CHECK(error.rotation_deg < 0.2);
  CHECK(error.translation_m < 0.05);
}

TEST_CASE("DPCM rejects bad input, naming it") {
  const auto& cloud = lidar_cloud();
  const auto& image = camera_render().image;
  const std::vector<lcec::Isometry3<double>> views = {true_pose()};

  const lcec::Image<lcec::Rgb8> small(320, 200);
  const std::string wrong_image = message_of<lcec::InvalidArgument>([&] { lcec::dual_path_matching(cloud, small, kCamera, views, {}); });
  CHECK(contains(wrong_image, "image is 320x200"));
  CHECK(contains(wrong_image, "640x400"));

  const std::vector<lcec::PointXYZI> empty;
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::dual_path_matching(empty, image, kCamera, views, {}); }), "cloud"));

  std::vector<lcec::PointXYZI> with_nan = cloud;
  with_nan[1234].y = std::numeric_limits<float>::quiet_NaN();
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::dual_path_matching(with_nan, image, kCamera, views, {}); }), "point 1234"));

  const auto wrong_depth = [](const lcec::Image<lcec::Rgb8>&) { return lcec::Image<float>(320, 200); };
  const std::string depth_message = message_of<lcec::InvalidArgument>(
      [&] { lcec::dual_path_matching(cloud, image, kCamera, views, views, lcec::GraphSegmenter{}, wrong_depth); });
  CHECK(contains(depth_message, "depth estimator"));
  CHECK(contains(depth_message, "320x200"));

  // A mask whose box runs past the right and bottom borders.
  const auto outside_mask = [] {
    lcec::Mask m;
    m.box = lcec::BoxI{600, 390, 50, 20};
    m.bits.assign(50 * 20, 1);
    m.area = 50 * 20;
    return m;
  };
  const auto bad_camera_segmenter = [&](const lcec::Image<float>&, lcec::ImageKind) { return std::vector<lcec::Mask>{outside_mask()}; };
  const std::string camera_message = message_of<lcec::InvalidArgument>(
      [&] { lcec::dual_path_matching(cloud, image, kCamera, views, {}, bad_camera_segmenter); });
  CHECK(contains(camera_message, "camera mask 0"));
  CHECK(contains(camera_message, "leaves"));

  // Only the virtual views get the bad mask: the error comes out of the view threads.
  const auto bad_view_segmenter = [&](const lcec::Image<float>&, lcec::ImageKind kind) {
    if (kind == lcec::ImageKind::camera_rgb || kind == lcec::ImageKind::camera_depth) return std::vector<lcec::Mask>{};
    return std::vector<lcec::Mask>{outside_mask()};
  };
  lcec::DpcmOptions two_threads;
  two_threads.num_threads = 2;
  const std::string view_message = message_of<lcec::InvalidArgument>([&] {
    lcec::dual_path_matching(cloud, image, kCamera, {true_pose(), true_pose()}, {}, bad_view_segmenter, lcec::NoDepthEstimator{}, two_threads);
  });
  CHECK(contains(view_message, "virtual-view mask 0"));
  CHECK(contains(view_message, "leaves"));

  // An inconsistent mask (area disagrees with its bits) is named too.
  const auto inconsistent_segmenter = [&](const lcec::Image<float>&, lcec::ImageKind) {
    lcec::Mask m;
    m.box = lcec::BoxI{10, 10, 4, 4};
    m.bits.assign(16, 1);
    m.area = 3;
    return std::vector<lcec::Mask>{m};
  };
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::dual_path_matching(cloud, image, kCamera, views, {}, inconsistent_segmenter); }),
                 "mask 0"));
}

TEST_CASE("DPCM and solve_scene_pose in float: the double run's correspondences, and the pose within the same bounds") {
  const lcec::PinholeCamera<float> camera = kCamera.cast<float>();
  const lcec::Isometry3<float> view = true_pose().cast<float>();
  const lcec::DpcmResult<float> result = lcec::dual_path_matching(lidar_cloud(), camera_render().image, camera, {view}, {});
  const std::size_t double_count = textural_result().correspondences.size();
  MESSAGE("float: " << result.correspondences.size() << " correspondences, double: " << double_count);
  // Float moves a projection across a pixel boundary now and then, so a mask may gain or
  // lose a pixel; the correspondences may differ by a few, no more.
  CHECK(std::abs(static_cast<double>(result.correspondences.size()) - static_cast<double>(double_count)) <= 0.1 * double_count);
  int correct = 0;
  for (const auto& c : result.correspondences) {
    lcec::Correspondence<double> as_double;
    as_double.point_lidar = c.point_lidar.cast<double>();
    as_double.pixel = c.pixel.cast<double>();
    if (reprojection_error(as_double) <= 2.0) ++correct;
  }
  CHECK(correct >= 0.9 * static_cast<double>(result.correspondences.size()));
  const auto scene = result.scene_correspondences();
  REQUIRE(scene.size() >= 12);
  const auto pose = lcec::solve_scene_pose(scene, camera);
  REQUIRE_MESSAGE(pose.ok(), pose.reason);
  const auto error = lcec::calibration_error(pose.T_camera_lidar.cast<double>(), true_pose());
  MESSAGE("float pose error " << error.rotation_deg << " deg, " << error.translation_m << " m");
  CHECK(error.rotation_deg < 0.2);
  CHECK(error.translation_m < 0.05);
}
