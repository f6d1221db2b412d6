#include "lcec/sim/street.hpp"

#include <doctest/doctest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/image.hpp"
#include "lcec/core/metrics.hpp"
#include "lcec/core/random.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/projection/layout.hpp"
#include "test_helpers.hpp"

namespace {

using lcec::test::contains;
using lcec::test::message_of;
namespace sim = lcec::sim;

constexpr double kDeg = EIGEN_PI / 180.0;

/// Small and fast: a VLP-16 and a half-size KITTI camera (621 x 188), no noise unless asked.
sim::StreetOptions small_options(bool noise = false) {
  sim::StreetOptions options;
  options.scenes = 2;
  options.lidar = sim::LidarModel::vlp16();
  options.camera = sim::kitti_like_camera().scaled(0.5);
  options.supersample = 1;
  if (!noise) {
    options.lidar.range_noise_m = 0;
    options.lidar.intensity_noise = 0;
    options.image_noise = 0;
  }
  return options;
}

/// Of the scene's LiDAR points that the truth projects into the image: how many there are,
/// and how many land on a pixel whose camera depth matches theirs. Rounding to the pixel
/// centre moves along surfaces: 2% + 5 cm; occluded points (seen by the LiDAR, hidden from
/// the camera) and silhouettes fail it.
/// `camera` is the sequence's images' (sequence.camera, or its fisheye); points the camera
/// sees at or beyond 90 degrees have no depth to compare and are not counted.
template <class Camera>
std::pair<int, int> depth_agreement(const Camera& camera, const sim::StreetSequence& sequence, const sim::SimScene& scene) {
  int in_image = 0, agree = 0;
  for (const lcec::PointXYZI& p : scene.cloud) {
    const Eigen::Vector3d pc = sequence.T_camera_lidar * Eigen::Vector3d(p.x, p.y, p.z);
    Eigen::Vector2d uv;
    if (!(pc.z() > 0) || !camera.project(pc, uv) || !camera.in_image(uv)) continue;
    ++in_image;
    const float depth = scene.depth(static_cast<int>(std::lround(uv.x())), static_cast<int>(std::lround(uv.y())));
    agree += std::abs(depth - pc.z()) < 0.02 * pc.z() + 0.05;
  }
  return {in_image, agree};
}


bool same_cloud(const std::vector<lcec::PointXYZI>& a, const std::vector<lcec::PointXYZI>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(lcec::PointXYZI)) == 0;
}

template <class T>
bool same_image(const lcec::Image<T>& a, const lcec::Image<T>& b) {
  return a.width() == b.width() && a.height() == b.height() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

bool same_hit(const sim::Hit& a, const sim::Hit& b) { return a.t == b.t && a.primitive == b.primitive && a.face == b.face; }

}  // namespace

TEST_CASE("sequences are reproducible from the seed and differ between seeds") {
  const sim::StreetOptions options = small_options(true);
  const sim::StreetSequence a = sim::make_street_sequence(options);
  const sim::StreetSequence b = sim::make_street_sequence(options);
  sim::StreetOptions other = options;
  other.seed = 1;
  const sim::StreetSequence c = sim::make_street_sequence(other);
  REQUIRE(a.scenes.size() == 2);
  REQUIRE(c.scenes.size() == 2);
  for (std::size_t i = 0; i < a.scenes.size(); ++i) {
    CHECK(same_cloud(a.scenes[i].cloud, b.scenes[i].cloud));
    CHECK(same_image(a.scenes[i].image, b.scenes[i].image));
    CHECK(same_image(a.scenes[i].depth, b.scenes[i].depth));
    CHECK(a.scenes[i].T_world_lidar.isApprox(b.scenes[i].T_world_lidar, 0.0));
    CHECK_FALSE(same_cloud(a.scenes[i].cloud, c.scenes[i].cloud));
    CHECK_FALSE(same_image(a.scenes[i].image, c.scenes[i].image));
  }
  // The two scenes of one sequence differ too (their poses and noise).
  CHECK_FALSE(same_cloud(a.scenes[0].cloud, a.scenes[1].cloud));
}

TEST_CASE("the trajectory runs along the street in the driving lane") {
  sim::StreetOptions options;
  options.scenes = 20;
  options.scene_spacing_m = 6.5;
  const std::vector<lcec::Isometry3d> poses = sim::street_trajectory(options);
  REQUIRE(poses.size() == 20);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Vector3d t = poses[i].translation();
    CHECK(t.x() == doctest::Approx(6.5 * static_cast<double>(i)).epsilon(1e-12));
    CHECK(t.y() >= -2.15);
    CHECK(t.y() <= -1.35);
    CHECK(t.z() == 1.73);
    const Eigen::Matrix3d R = poses[i].linear();
    CHECK(std::abs(R(2, 2) - 1.0) < 1e-15);  // yaw only
    CHECK(std::abs(std::atan2(R(1, 0), R(0, 0))) <= 3.0 * kDeg);
  }
  CHECK(sim::street_length(options) == doctest::Approx(19 * 6.5 + 80.0));
}

TEST_CASE("the default T_camera_lidar is KITTI-like: 0.8 deg from front-facing, camera 0.27 m ahead") {
  const lcec::Isometry3d T = sim::default_T_camera_lidar();
  const Eigen::Matrix3d offset = T.linear() * lcec::front_facing_rotation<double>().linear().transpose();
  CHECK(Eigen::AngleAxisd(offset).angle() / kDeg == doctest::Approx(0.8).epsilon(1e-9));
  CHECK(T.translation().isApprox(Eigen::Vector3d(0.06, -0.08, -0.27), 1e-12));
  const Eigen::Vector3d centre_lidar = lcec::camera_centre_in_lidar(T);
  CHECK(centre_lidar.x() == doctest::Approx(0.27).epsilon(0.02));
  const lcec::PinholeCamerad camera = sim::kitti_like_camera();
  CHECK(camera.width() == 1242);
  CHECK(camera.height() == 375);
}

TEST_CASE("the grid walk gives exactly the brute-force hits") {
  const sim::StreetWorld world = sim::make_street_world(150.0, 3);
  lcec::Random rng(9);
  const sim::StreetOptions options;
  int hits = 0, checked = 0;
  // Random rays from sensor-like positions, including near-horizontal, axis-parallel and
  // vertical ones, and from the street's ends.
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d o(rng.uniform(-85.0, 155.0), rng.uniform(-3.5, 3.5), rng.uniform(0.5, 3.0));
    Eigen::Vector3d d(rng.normal(), rng.normal(), 0.3 * rng.normal());
    if (i % 50 == 0) d = Eigen::Vector3d(i % 100 == 0 ? 1.0 : 0.0, i % 100 == 0 ? 0.0 : -1.0, 0.0);
    if (i % 97 == 0) d = Eigen::Vector3d(0.0, 0.0, -1.0);
    if (i % 89 == 0) d = Eigen::Vector3d(0.0, 0.0, 1.0);
    const double t_max = i % 2 == 0 ? 120.0 : std::numeric_limits<double>::infinity();
    const sim::Hit fast = sim::cast_ray(world, o, d, t_max);
    const sim::Hit slow = sim::cast_ray_brute_force(world, o, d, t_max);
    INFO("ray " << i);
    CHECK(same_hit(fast, slow));
    hits += fast.found();
    ++checked;
  }
  CHECK(hits > checked / 2);  // the sample is not dominated by misses
  // The LiDAR rays of one scan, subsampled.
  const lcec::Isometry3d T = sim::street_trajectory(options)[3];
  int mismatches = 0;
  for (const double el : options.lidar.elevations_deg) {
    for (int k = 0; k < options.lidar.azimuth_steps; k += 7) {
      const double az = 2.0 * EIGEN_PI * k / options.lidar.azimuth_steps;
      const Eigen::Vector3d d =
          T.linear() * Eigen::Vector3d(std::cos(el * kDeg) * std::cos(az), std::cos(el * kDeg) * std::sin(az), std::sin(el * kDeg));
      mismatches += !same_hit(sim::cast_ray(world, T.translation(), d, 120.0), sim::cast_ray_brute_force(world, T.translation(), d, 120.0));
    }
  }
  CHECK(mismatches == 0);
}

TEST_CASE("noise-free LiDAR points: ground at -1.73 m, ranges of an independent brute-force cast") {
  const sim::StreetOptions options = small_options();
  const sim::StreetWorld world = sim::make_street_world(sim::street_length(options), options.seed);
  const lcec::Isometry3d T = sim::street_trajectory(options)[1];
  sim::SimScene scene;
  sim::scan_lidar(world, T, options.lidar, 5, scene);
  REQUIRE(scene.cloud.size() == scene.labels.size());
  REQUIRE(scene.rings.size() == scene.cloud.size());

  // In double: ground hits are at z = -1.73 in the LiDAR frame to 1e-9.
  const lcec::Isometry3d T_lidar_world = T.inverse();
  int ground_rays = 0;
  for (const double el : options.lidar.elevations_deg) {
    for (int k = 0; k < options.lidar.azimuth_steps; k += 11) {
      const double az = 2.0 * EIGEN_PI * k / options.lidar.azimuth_steps;
      const Eigen::Vector3d d =
          T.linear() * Eigen::Vector3d(std::cos(el * kDeg) * std::cos(az), std::cos(el * kDeg) * std::sin(az), std::sin(el * kDeg));
      const sim::Hit hit = sim::cast_ray(world, T.translation(), d, options.lidar.max_range_m);
      if (!hit.found() || sim::surface_kind(world, hit) != sim::SurfaceKind::ground) continue;
      ++ground_rays;
      CHECK(std::abs((T_lidar_world * (T.translation() + hit.t * d)).z() + 1.73) < 1e-9);
    }
  }
  CHECK(ground_rays > 100);

  // In the float cloud: ground points at -1.73 to float rounding, every range equal to a
  // brute-force cast of the ray rebuilt from the ring and the azimuth.
  int ground_points = 0, checked = 0;
  const double step = 2.0 * EIGEN_PI / options.lidar.azimuth_steps;
  for (std::size_t i = 0; i < scene.cloud.size(); i += 3) {
    const lcec::PointXYZI& p = scene.cloud[i];
    if (scene.labels[i] == sim::SurfaceKind::ground) {
      ++ground_points;
      CHECK(std::abs(p.z + 1.73) < 2e-6);
    }
    double az = std::atan2(static_cast<double>(p.y), static_cast<double>(p.x));
    if (az < 0) az += 2.0 * EIGEN_PI;
    const long k = std::lround(az / step) % options.lidar.azimuth_steps;
    const double el = options.lidar.elevations_deg[scene.rings[i]] * kDeg;
    const double a = static_cast<double>(k) * step;
    const Eigen::Vector3d d = T.linear() * Eigen::Vector3d(std::cos(el) * std::cos(a), std::cos(el) * std::sin(a), std::sin(el));
    const sim::Hit hit = sim::cast_ray_brute_force(world, T.translation(), d, options.lidar.max_range_m);
    REQUIRE(hit.found());
    const double range = std::sqrt(double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z);
    CHECK(std::abs(range - hit.t) < 1e-5 * std::max(1.0, hit.t));
    CHECK(sim::surface_kind(world, hit) == scene.labels[i]);
    ++checked;
  }
  CHECK(ground_points > 500);
  CHECK(checked > 5000);
}

TEST_CASE("every LiDAR point lies on one of the model's beams; ranges and intensities in their limits") {
  sim::StreetOptions options;  // 64 beams with noise
  const sim::StreetWorld world = sim::make_street_world(sim::street_length(options), options.seed);
  sim::SimScene scene;
  sim::scan_lidar(world, sim::street_trajectory(options)[0], options.lidar, 1, scene);
  REQUIRE(!scene.cloud.empty());
  int wrong_beam = 0;
  for (std::size_t i = 0; i < scene.cloud.size(); ++i) {
    const lcec::PointXYZI& p = scene.cloud[i];
    const double el = std::atan2(double(p.z), std::hypot(double(p.x), double(p.y))) / kDeg;
    // Range noise moves a point along its ray: the elevation stays the beam's to float rounding.
    double nearest = 1e9;
    for (const double e : options.lidar.elevations_deg) nearest = std::min(nearest, std::abs(el - e));
    wrong_beam += nearest > 1e-3 || std::abs(el - options.lidar.elevations_deg[scene.rings[i]]) > 1e-3;
    const double range = std::sqrt(double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z);
    // 6 sigma of the range noise around the limits.
    CHECK(range >= options.lidar.min_range_m - 0.12);
    CHECK(range <= options.lidar.max_range_m + 0.12);
    CHECK(p.intensity >= 0.0f);
    CHECK(p.intensity <= 1.0f);
  }
  CHECK(wrong_beam == 0);
  // Lane markings are bright in intensity, asphalt dark: intensity follows the albedo.
  std::vector<float> ground;
  for (std::size_t i = 0; i < scene.cloud.size(); ++i)
    if (scene.labels[i] == sim::SurfaceKind::ground) ground.push_back(scene.cloud[i].intensity);
  REQUIRE(ground.size() > 1000);
  std::nth_element(ground.begin(), ground.begin() + static_cast<std::ptrdiff_t>(ground.size() / 2), ground.end());
  CHECK(ground[ground.size() / 2] < 0.3f);
  CHECK(std::count_if(ground.begin(), ground.end(), [](float v) { return v > 0.5f; }) > 100);
}

TEST_CASE("points per scan for 128, 64, 32 and 16 beams") {
  const sim::StreetWorld world = sim::make_street_world(80.0, 0);
  const lcec::Isometry3d T = sim::street_trajectory(sim::StreetOptions{})[0];
  // Most rays hit something in a street canyon; upward ones along the street see the sky.
  struct Expect {
    int beams;
    std::size_t lo, hi;
  };
  for (const Expect e : {Expect{128, 200000, 262144}, Expect{64, 115000, 133312}, Expect{32, 55000, 72000}, Expect{16, 20000, 28800}}) {
    const sim::LidarModel lidar = sim::LidarModel::with_beams(e.beams);
    CHECK(lidar.elevations_deg.size() == static_cast<std::size_t>(e.beams));
    sim::SimScene scene;
    sim::scan_lidar(world, T, lidar, 0, scene);
    INFO(e.beams << " beams: " << scene.cloud.size() << " points");
    CHECK(scene.cloud.size() >= e.lo);
    CHECK(scene.cloud.size() <= e.hi);
  }
  const sim::LidarModel hdl64 = sim::LidarModel::hdl64();
  CHECK(*std::min_element(hdl64.elevations_deg.begin(), hdl64.elevations_deg.end()) == doctest::Approx(-24.8));
  CHECK(*std::max_element(hdl64.elevations_deg.begin(), hdl64.elevations_deg.end()) == doctest::Approx(2.0));
  CHECK(360.0 / hdl64.azimuth_steps == doctest::Approx(0.1728).epsilon(1e-3));
}

/// Of the 0.5 x 0.5 deg cells (in the plane of the rays' angles from the x axis) wholly inside
/// a 30 deg cone, the fraction some ray falls in.
double rosette_coverage(const std::vector<Eigen::Vector3d>& rays) {
  const double cell_deg = 0.5;
  const int half = 60;  // cells from the axis to 30 deg
  std::vector<char> hit(static_cast<std::size_t>(4 * half * half), 0);
  for (const Eigen::Vector3d& d : rays) {
    const double angle = std::acos(std::clamp(d.x(), -1.0, 1.0)) / kDeg / cell_deg, azimuth = std::atan2(d.z(), d.y());
    const int i = static_cast<int>(std::floor(angle * std::cos(azimuth))) + half, j = static_cast<int>(std::floor(angle * std::sin(azimuth))) + half;
    if (i >= 0 && i < 2 * half && j >= 0 && j < 2 * half) hit[static_cast<std::size_t>(j * 2 * half + i)] = 1;
  }
  int inside = 0, covered = 0;
  for (int j = 0; j < 2 * half; ++j) {
    for (int i = 0; i < 2 * half; ++i) {
      if (std::hypot(i + 0.5 - half, j + 0.5 - half) > half - 1) continue;
      ++inside;
      covered += hit[static_cast<std::size_t>(j * 2 * half + i)];
    }
  }
  return double(covered) / inside;
}

TEST_CASE("the rosette LiDAR: rays inside its cone, a pattern that does not repeat, coverage that grows with integration") {
  const sim::LidarModel livox = sim::LidarModel::livox_rosette();
  REQUIRE(livox.rosette);
  CHECK_NOTHROW(livox.validate());
  std::vector<Eigen::Vector3d> rays, later;
  std::vector<std::uint16_t> ring;
  livox.rays(0.0, rays, ring);
  REQUIRE(rays.size() == 24000);  // 240k points/s over 0.1 s
  REQUIRE(ring.size() == rays.size());
  double widest = 0;
  for (std::size_t k = 0; k < rays.size(); ++k) {
    CHECK(rays[k].norm() == doctest::Approx(1.0).epsilon(1e-12));
    widest = std::max(widest, std::acos(std::clamp(rays[k].x(), -1.0, 1.0)) / kDeg);
    CHECK(ring[k] == k / 4000);  // laser by laser
  }
  CHECK(widest <= 35.2 + 1e-9);
  CHECK(widest > 35.0);  // the rim is reached

  // The next sweep fires elsewhere: most of its rays are > 0.05 deg from every ray of this one.
  livox.rays(0.1, later, ring);
  int elsewhere = 0;
  for (std::size_t k = 0; k < later.size(); k += 20) {
    double nearest = 1e9;
    for (const Eigen::Vector3d& d : rays) nearest = std::min(nearest, (d - later[k]).norm());
    elsewhere += nearest > 0.05 * kDeg;
  }
  CHECK(elsewhere > 0.9 * static_cast<double>(later.size() / 20));

  // Coverage of 0.5 deg cells: about 70 % in 0.1 s, all but a few in 0.3 s.
  const double one_sweep = rosette_coverage(rays);
  std::vector<Eigen::Vector3d> three = rays;
  for (int k = 1; k < 3; ++k) {
    livox.rays(0.1 * k, later, ring);
    three.insert(three.end(), later.begin(), later.end());
  }
  const double three_sweeps = rosette_coverage(three);
  INFO("coverage " << one_sweep << " in one sweep, " << three_sweeps << " in three");
  CHECK(one_sweep > 0.5);
  CHECK(one_sweep < 0.85);
  CHECK(three_sweeps > 0.98);

  // Scanned: points only inside the cone, rings are lasers.
  const sim::StreetWorld world = sim::make_street_world(80.0, 0);
  sim::SimScene scene;
  sim::scan_lidar(world, sim::street_trajectory(sim::StreetOptions{})[0], livox, 0, scene);
  CHECK(scene.cloud.size() > 12000);  // the rays above the street's buildings see the sky
  CHECK(scene.cloud.size() <= 24000);
  int outside = 0;
  for (std::size_t k = 0; k < scene.cloud.size(); ++k) {
    const lcec::PointXYZI& p = scene.cloud[k];
    outside += std::acos(p.x / std::sqrt(double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z)) > 35.2 * kDeg + 1e-5 || scene.rings[k] >= 6;
  }
  CHECK(outside == 0);
}

TEST_CASE("a static rosette rig: sweeps with identity poses that fill the pattern in") {
  sim::StreetOptions options = small_options();
  options.scenes = 1;
  options.lidar = sim::LidarModel::livox_rosette();
  options.lidar.range_noise_m = 0;
  options.sweeps = 3;
  options.sweep_spacing_m = 0;
  const sim::StreetSequence sequence = sim::make_street_sequence(options);
  const sim::SimScene& scene = sequence.scenes[0];
  REQUIRE(scene.extra_sweeps.size() == 2);
  for (std::size_t k = 0; k < 2; ++k) {
    CHECK(scene.T_scene_sweeps[k].isApprox(lcec::Isometry3d::Identity(), 0.0));
    REQUIRE(!scene.extra_sweeps[k].empty());
    // A different pattern of the same scene: its first point is not the main sweep's.
    const lcec::PointXYZI& a = scene.extra_sweeps[k][0];
    const lcec::PointXYZI& b = scene.cloud[0];
    CHECK(std::abs(a.x - b.x) + std::abs(a.y - b.y) + std::abs(a.z - b.z) > 1e-3f);
  }
}

TEST_CASE("LiDAR points project onto camera pixels of the same depth") {
  const sim::StreetOptions options = small_options();
  const sim::StreetSequence sequence = sim::make_street_sequence(options);
  const auto [in_image, agree] = depth_agreement(sequence.camera, sequence, sequence.scenes[1]);
  INFO(agree << " of " << in_image << " points agree");
  CHECK(in_image > 1500);
  CHECK(agree >= 0.95 * in_image);
}

TEST_CASE("rigs: clouds in a vehicle frame, a sideways and a backward camera keep points and pixels consistent") {
  for (const sim::Rig& rig : {sim::vehicle_frame_rig(), sim::side_camera_rig(), sim::rear_camera_rig()}) {
    CAPTURE(rig.name);
    sim::StreetOptions options = small_options();
    rig.apply(options);
    options.camera = rig.camera.resized(rig.camera.width() / 4, rig.camera.height() / 4);  // cheap to render, same distortion
    const sim::StreetSequence sequence = sim::make_street_sequence(options);
    // The truth maps the clouds' frame: T_camera_lidar * T_cloud_lidar^-1.
    CHECK(sequence.T_camera_lidar.isApprox(rig.T_camera_lidar * rig.T_cloud_lidar.inverse(), 1e-12));
    // The nominal mounting is a few degrees and centimetres from the truth, as a user's would be.
    const lcec::CalibrationError<double> nominal = lcec::calibration_error(rig.nominal_T_camera_cloud, sequence.T_camera_lidar);
    CHECK(nominal.geodesic_deg > 1.0);
    CHECK(nominal.geodesic_deg < 3.0);
    CHECK(nominal.translation_m < 0.1);
    // The sensor sits at the nominal LiDAR origin of the clouds' frame.
    CHECK((rig.T_cloud_lidar.translation() - rig.nominal_lidar_origin).norm() < 0.05);
    const auto [in_image, agree] = depth_agreement(sequence.camera, sequence, sequence.scenes[1]);
    INFO(agree << " of " << in_image << " points agree");
    CHECK(in_image > 1000);
    CHECK(agree >= 0.9 * in_image);
  }
  // A cloud frame that is not rigid is refused by name.
  // (the fisheye rig has its own case below)
  sim::StreetOptions bad = small_options();
  bad.T_cloud_lidar.linear() *= 2.0;
  CHECK_THROWS_WITH_AS(bad.validate(), doctest::Contains("T_cloud_lidar"), lcec::InvalidArgument);
}

TEST_CASE("fisheye rig: images rendered through the 190 deg lens, black beyond its image circle, points on pixels of their depth") {
  const sim::Rig rig = sim::fisheye_rig();
  REQUIRE(rig.fisheye);
  sim::StreetOptions options = small_options();
  rig.apply(options);
  options.fisheye = rig.fisheye->resized(640, 480);  // cheaper to render, the same lens
  const sim::StreetSequence sequence = sim::make_street_sequence(options);
  REQUIRE(sequence.fisheye);
  const sim::SimScene& scene = sequence.scenes[1];
  REQUIRE(scene.image.width() == 640);
  REQUIRE(scene.image.height() == 480);
  // The corners lie beyond the 95 deg image circle (radius ~267 px here): black, no depth.
  for (const auto& [u, v] : {std::pair{0, 0}, std::pair{639, 0}, std::pair{0, 479}, std::pair{639, 479}}) {
    CHECK(scene.image(u, v) == lcec::Rgb8{0, 0, 0});
    CHECK(scene.depth(u, v) == 0.0f);
  }
  // Left and right of the circle's centre, 92 deg from the axis, the street is still seen.
  CHECK(scene.image(60, 240) != lcec::Rgb8{0, 0, 0});
  CHECK(scene.image(580, 240) != lcec::Rgb8{0, 0, 0});
  const lcec::CalibrationError<double> nominal = lcec::calibration_error(rig.nominal_T_camera_cloud, sequence.T_camera_lidar);
  CHECK(nominal.geodesic_deg > 1.0);
  CHECK(nominal.geodesic_deg < 3.0);
  const auto [in_image, agree] = depth_agreement(*sequence.fisheye, sequence, scene);
  INFO(agree << " of " << in_image << " points agree");
  CHECK(in_image > 1000);
  // Measured 0.90: a pixel spans 0.36 deg here, and in the periphery rounding to its centre
  // slides far along the grazing road and walls.
  CHECK(agree >= 0.85 * in_image);
}

TEST_CASE("sweeps: taken metres back along the drive, their poses map them onto the scene's surfaces") {
  for (const sim::Rig& rig : {sim::kitti_rig(), sim::vehicle_frame_rig()}) {
    CAPTURE(rig.name);
    sim::StreetOptions options = small_options();
    rig.apply(options);
    options.camera = rig.camera.resized(rig.camera.width() / 2, rig.camera.height() / 2);
    options.sweeps = 3;
    const sim::StreetSequence sequence = sim::make_street_sequence(options);
    const sim::SimScene& scene = sequence.scenes[1];
    REQUIRE(scene.extra_sweeps.size() == 2);
    REQUIRE(scene.T_scene_sweeps.size() == 2);
    for (std::size_t k = 0; k < 2; ++k) {
      CAPTURE(k);
      // Sweep k + 1 was taken k + 1 metres back along the LiDAR's x, seen from the clouds' frame.
      const lcec::Isometry3d T_lidar_sweep(Eigen::Translation3d(-(static_cast<double>(k) + 1.0), 0, 0));
      CHECK(scene.T_scene_sweeps[k].isApprox(rig.T_cloud_lidar * T_lidar_sweep * rig.T_cloud_lidar.inverse(), 1e-12));
      CHECK_FALSE(same_cloud(scene.extra_sweeps[k], scene.cloud));
      // Moved by its pose, the sweep lies on the surfaces the camera sees at the scene.
      sim::SimScene moved = scene;
      moved.cloud.clear();
      for (const lcec::PointXYZI& p : scene.extra_sweeps[k]) {
        const Eigen::Vector3f q = (scene.T_scene_sweeps[k] * Eigen::Vector3d(p.x, p.y, p.z)).cast<float>();
        moved.cloud.push_back({q.x(), q.y(), q.z(), p.intensity});
      }
      const auto [in_image, agree] = depth_agreement(sequence.camera, sequence, moved);
      INFO(agree << " of " << in_image << " points agree");
      CHECK(in_image > 1000);
      CHECK(agree >= 0.85 * in_image);  // sweep 0: >= 0.9 (occlusions differ from a point metres back)
    }
  }
  // Odometry noise moves the poses by about the stated amount; the points are the same.
  sim::StreetOptions options = small_options();
  options.scenes = 1;
  options.sweeps = 2;
  const sim::StreetSequence exact = sim::make_street_sequence(options);
  options.sweep_pose_noise_deg = 0.05;
  options.sweep_pose_noise_m = 0.01;
  const sim::StreetSequence noisy = sim::make_street_sequence(options);
  CHECK(same_cloud(exact.scenes[0].extra_sweeps[0], noisy.scenes[0].extra_sweeps[0]));
  const lcec::CalibrationError<double> noise = lcec::calibration_error(noisy.scenes[0].T_scene_sweeps[0], exact.scenes[0].T_scene_sweeps[0]);
  CHECK(noise.geodesic_deg == doctest::Approx(0.05).epsilon(1e-6));
  CHECK(noise.translation_m == doctest::Approx(0.01).epsilon(1e-6));
  options.sweeps = 0;
  CHECK_THROWS_WITH_AS(options.validate(), doctest::Contains("sweeps must be in [1, 50]"), lcec::InvalidArgument);
}

TEST_CASE("the image: sky bright at the top, textured, with texture edges that are not depth edges") {
  const sim::StreetOptions options = small_options(true);
  const sim::StreetSequence sequence = sim::make_street_sequence(options);
  const sim::SimScene& scene = sequence.scenes[0];
  const int w = scene.image.width(), h = scene.image.height();
  REQUIRE(w == 621);
  REQUIRE(h == 188);
  int sky_top = 0;
  for (int u = 0; u < w; ++u) {
    if (scene.depth(u, 0) != 0.0f) continue;
    ++sky_top;
    CHECK(lcec::luma(scene.image(u, 0)) > 180.0f);
  }
  CHECK(sky_top > w / 10);
  double sum = 0, sum2 = 0;
  int sky = 0;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      const double y = lcec::luma(scene.image(u, v));
      sum += y;
      sum2 += y * y;
      sky += scene.depth(u, v) == 0.0f;
    }
  }
  const double n = double(w) * h, mean = sum / n;
  CHECK(std::sqrt(sum2 / n - mean * mean) > 30.0);
  CHECK(sky < 0.4 * n);  // mostly street, buildings and cars
  // Texture edges (windows, lane markings): a luma step > 40 between horizontal neighbours
  // whose depths differ by < 1%.
  int texture_edges = 0;
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u + 1 < w; ++u) {
      const float d0 = scene.depth(u, v), d1 = scene.depth(u + 1, v);
      if (d0 == 0.0f || d1 == 0.0f || std::abs(d0 - d1) > 0.01f * d0) continue;
      texture_edges += std::abs(lcec::luma(scene.image(u, v)) - lcec::luma(scene.image(u + 1, v))) > 40.0f;
    }
  }
  CHECK(texture_edges > 300);
}

TEST_CASE("supersampling changes only the colour, not the depth") {
  sim::StreetOptions options = small_options();
  options.camera = sim::kitti_like_camera().scaled(0.25);
  const sim::StreetWorld world = sim::make_street_world(sim::street_length(options), 0);
  const lcec::Isometry3d T = sim::street_trajectory(options)[0];
  sim::SimScene one, two;
  sim::render_camera(world, T, options, 0, one);
  options.supersample = 2;
  sim::render_camera(world, T, options, 0, two);
  CHECK(same_image(one.depth, two.depth));
  CHECK_FALSE(same_image(one.image, two.image));
}

TEST_CASE("bad options are rejected with the field's name") {
  const auto message = [](const auto& mutate) {
    sim::StreetOptions options;
    mutate(options);
    return message_of<lcec::InvalidArgument>([&] { options.validate(); });
  };
  CHECK(contains(message([](sim::StreetOptions& o) { o.scenes = 0; }), "scenes"));
  CHECK(contains(message([](sim::StreetOptions& o) { o.scene_spacing_m = -1; }), "scene_spacing_m"));
  CHECK(contains(message([](sim::StreetOptions& o) { o.lidar_height_m = std::nan(""); }), "lidar_height_m"));
  CHECK(contains(message([](sim::StreetOptions& o) { o.image_noise = -0.5; }), "image_noise"));
  CHECK(contains(message([](sim::StreetOptions& o) { o.supersample = 0; }), "supersample"));
  CHECK(contains(message([](sim::StreetOptions& o) { o.T_camera_lidar.linear() *= 2.0; }), "T_camera_lidar"));
  CHECK(contains(message([](sim::StreetOptions& o) { o.lidar.elevations_deg.clear(); }), "lidar: LidarModel::elevations_deg"));
  CHECK(contains(message([](sim::StreetOptions& o) { o.lidar.elevations_deg.push_back(95.0); }), "elevations_deg"));
  CHECK(contains(message([](sim::StreetOptions& o) { o.lidar.azimuth_steps = 0; }), "azimuth_steps"));
  CHECK(contains(message([](sim::StreetOptions& o) { o.lidar.min_range_m = -1; }), "min_range_m"));
  CHECK(contains(message([](sim::StreetOptions& o) { o.lidar.max_range_m = 0.5; }), "max_range_m"));
  CHECK(contains(message([](sim::StreetOptions& o) { o.lidar.range_noise_m = -1; }), "range_noise_m"));
  CHECK(contains(message([](sim::StreetOptions& o) { o.lidar.intensity_noise = std::nan(""); }), "intensity_noise"));
  CHECK(contains(message_of<lcec::InvalidArgument>([] { (void)sim::LidarModel::with_beams(8); }), "beams"));
  const auto rosette_message = [&](const auto& mutate) {
    return message([&](sim::StreetOptions& o) {
      o.lidar = sim::LidarModel::livox_rosette();
      mutate(*o.lidar.rosette);
    });
  };
  CHECK(contains(rosette_message([](sim::RosettePattern& r) { r.fov_deg = 180; }), "lidar: LidarModel::rosette.fov_deg"));
  CHECK(contains(rosette_message([](sim::RosettePattern& r) { r.lasers = 0; }), "rosette.lasers"));
  CHECK(contains(rosette_message([](sim::RosettePattern& r) { r.integration_s = std::nan(""); }), "integration_s"));
  CHECK(contains(rosette_message([](sim::RosettePattern& r) { r.points_per_second = 1e12; }), "points_per_second"));
  CHECK(contains(rosette_message([](sim::RosettePattern& r) { r.prism2_hz = r.prism1_hz; }), "prism1_hz"));
  CHECK(contains(message_of<lcec::InvalidArgument>([] { (void)sim::make_street_world(-1.0, 0); }), "length_m"));
  sim::StreetOptions bad;
  bad.scenes = -2;
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { (void)sim::make_street_sequence(bad); }), "scenes"));
  CHECK_NOTHROW(sim::StreetOptions{}.validate());
  CHECK_NOTHROW(sim::LidarModel::hdl32().validate());
}
