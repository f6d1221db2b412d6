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
#include "test_helpers.hpp"

namespace {

using lcec::test::contains;
using lcec::test::message_of;

const lcec::PinholeCamerad kCamera(450.0, 450.0, 319.5, 199.5, 640, 400);

/// A fronto-parallel rectangle of the LiDAR frame: the plane x = `x`, y in [y0, y1], z in
/// [z0, z1], of uniform albedo.
struct Rectangle {
  double x, y0, y1, z0, z1;
  double albedo;
  lcec::Rgb8 tint;  // a mild per-rectangle colour, scaled by the albedo
};

const std::vector<Rectangle>& rectangles() {
  // Laid out so that no two overlap in the camera or the LiDAR view, and all keep > 20 px
  // from where the LiDAR's elevation range ends in the image (v ~ 120 and ~ 320): pixel
  // boxes at the true pose, roughly A u 123-235 v 171-284, B u 263-357 v 162-237,
  // C u 454-544 v 207-290, D u 407-494 v 155-185, E u 38-106 v 159-211, F u 287-352 v 257-296.
  static const std::vector<Rectangle> r = {
      {8.0, 1.5, 3.5, -1.5, 0.5, 0.80, {255, 235, 225}},    // A
      {12.0, -1.0, 1.5, -1.0, 1.0, 0.50, {230, 250, 255}},  // B
      {6.0, -3.0, -1.8, -1.2, -0.1, 0.90, {255, 255, 235}},  // C
      {18.0, -7.0, -3.5, 0.6, 1.8, 0.30, {240, 255, 240}},  // D
      {20.0, 9.5, 12.5, -0.5, 1.8, 0.65, {255, 240, 255}},  // E
      {14.0, -1.0, 1.0, -3.0, -1.8, 0.20, {250, 250, 250}}, // F
  };
  return r;
}

// The background plane. With the camera 0.27 m ahead of the LiDAR the camera sees some of
// it that the LiDAR does not (its shadow beside the near rectangles, up to ~9 px wide beside
// C at 6 m): the virtual view has holes there, as real ones do.
constexpr double kBackgroundX = 30.0;
constexpr double kBackgroundAlbedo = 0.05;

struct Hit {
  double s = std::numeric_limits<double>::infinity();  // ray parameter
  double albedo = 0;
  int rectangle = -1;  // -1: background, -2: nothing
};

/// Nearest hit of the ray o + s d (LiDAR frame, s > 0) with the rectangles and the background.
Hit cast(const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  Hit hit;
  hit.rectangle = -2;
  if (!(d.x() > 1e-9)) return hit;
  for (std::size_t i = 0; i < rectangles().size(); ++i) {
    const Rectangle& r = rectangles()[i];
    const double s = (r.x - o.x()) / d.x();
    if (!(s > 0) || s >= hit.s) continue;
    const Eigen::Vector3d p = o + s * d;
    if (p.y() < r.y0 || p.y() > r.y1 || p.z() < r.z0 || p.z() > r.z1) continue;
    hit.s = s;
    hit.albedo = r.albedo;
    hit.rectangle = static_cast<int>(i);
  }
  if (hit.rectangle == -2) {
    hit.s = (kBackgroundX - o.x()) / d.x();
    hit.albedo = kBackgroundAlbedo;
    hit.rectangle = -1;
  }
  return hit;
}

/// A dense scanning LiDAR at the origin: azimuth -45..45 deg in 0.08 deg steps, elevation
/// -15..10 deg in 0.15 deg steps (~188k rays), nearest hit per ray, intensity = albedo.
const std::vector<lcec::PointXYZI>& lidar_cloud() {
  static const std::vector<lcec::PointXYZI> cloud = [] {
    std::vector<lcec::PointXYZI> points;
    const double deg = EIGEN_PI / 180.0;
    for (int e = 0; e <= 250; ++e) {
      const double elevation = (-15.0 + 0.1 * e) * deg;
      for (int a = 0; a <= 1125; ++a) {
        const double azimuth = (-45.0 + 0.08 * a) * deg;
        const Eigen::Vector3d d(std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth), std::sin(elevation));
        const Hit hit = cast(Eigen::Vector3d::Zero(), d);
        if (hit.rectangle == -2) continue;
        const Eigen::Vector3d p = hit.s * d;
        points.push_back({static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()), static_cast<float>(hit.albedo)});
      }
    }
    return points;
  }();
  return cloud;
}

/// Ground truth: a small offset and a 0.5 deg rotation after the front-facing rotation.
lcec::Isometry3<double> true_pose() {
  lcec::Isometry3<double> offset = lcec::Isometry3<double>::Identity();
  offset.linear() = Eigen::AngleAxisd(0.5 * EIGEN_PI / 180.0, Eigen::Vector3d(1.0, -2.0, 0.5).normalized()).toRotationMatrix();
  offset.translation() = Eigen::Vector3d(0.06, -0.08, -0.27);
  return offset * lcec::front_facing_rotation<double>();
}

/// The camera's view of the scene: grey = albedo (mildly tinted) and the camera-frame depth,
/// one ray per pixel centre.
struct CameraRender {
  lcec::Image<lcec::Rgb8> image;
  lcec::Image<float> depth;
};

const CameraRender& camera_render() {
  static const CameraRender render = [] {
    CameraRender out{lcec::Image<lcec::Rgb8>(kCamera.width(), kCamera.height()), lcec::Image<float>(kCamera.width(), kCamera.height())};
    const lcec::Isometry3<double> T = true_pose();
    const Eigen::Matrix3d R_lidar_camera = T.linear().transpose();
    const Eigen::Vector3d centre = -(R_lidar_camera * T.translation());
    for (int v = 0; v < kCamera.height(); ++v) {
      for (int u = 0; u < kCamera.width(); ++u) {
        const Eigen::Vector3d ray_camera = kCamera.unproject(Eigen::Vector2d(u, v));  // z = 1
        const Hit hit = cast(centre, R_lidar_camera * ray_camera);
        lcec::Rgb8 colour{0, 0, 0};
        float depth = 100.0f;  // nothing hit: far
        if (hit.rectangle != -2) {
          const lcec::Rgb8 tint = hit.rectangle >= 0 ? rectangles()[static_cast<std::size_t>(hit.rectangle)].tint : lcec::Rgb8{255, 255, 255};
          const auto channel = [&](std::uint8_t t) {
            return static_cast<std::uint8_t>(std::lround(std::clamp(hit.albedo * t, 0.0, 255.0)));
          };
          colour = lcec::Rgb8{channel(tint.r), channel(tint.g), channel(tint.b)};
          depth = static_cast<float>(hit.s * ray_camera.z());
        }
        out.image(u, v) = colour;
        out.depth(u, v) = depth;
      }
    }
    return out;
  }();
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
  const CameraRender& render = camera_render();
  int estimator_calls = 0;
  const auto estimator = [&](const lcec::Image<lcec::Rgb8>& rgb) {
    ++estimator_calls;
    CHECK(rgb.width() == kCamera.width());
    return render.depth;  // the true camera-frame depth, metres
  };
  const auto result =
      lcec::dual_path_matching(lidar_cloud(), render.image, kCamera, {true_pose()}, {true_pose()}, lcec::GraphSegmenter{}, estimator);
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
  CHECK(textural == static_cast<int>(textural_result().correspondences.size()));
  int alone = 0;
  CHECK(textural_correct == correct_count(textural_result().correspondences, lcec::Pathway::textural, &alone));
  CHECK(result.views[0].correspondences == textural);
  CHECK(result.views[1].correspondences == spatial);
  // Measured (dpcm.hpp defaults of 2026-12-14 21:34): 74 spatial correspondences, 70 within
  // 2 px, all 74 within 5 px. (This ground-less scene still gets a "ground" from
  // fit_ground_plane — an 8 deg-tilted plane through the rectangles and the background, 15.9k
  // inliers — so the depth view lacks a 0.3 m band across each; it costs little here.)
  CHECK(spatial >= 12);
  CHECK(spatial_correct >= 0.9 * spatial);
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
