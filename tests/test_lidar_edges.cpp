// Tests of lcec/alignment/lidar_edges.hpp: on a synthetic scene (a fronto-parallel rectangle
// at 5 m in front of a wall at 20 m, one ray per view pixel, front-facing LiDAR frame) the edge
// points are exactly the rectangle's two vertical sides, with vertical directions and
// linearity 1; sparse beams; the margin; the linearity filter and min_points on added clutter;
// orientation_bin's convention; bad input; and, when ../shared/data is present, the counts per
// KITTI raw frame.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <doctest/doctest.h>
#include <limits>
#include <list>
#include <set>
#include <type_traits>
#include <string>
#include <utility>
#include <vector>

#include "lcec/alignment/lidar_edges.hpp"
#include "lcec/core/camera.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/random.hpp"
#include "lcec/io/kitti.hpp"
#include "lcec/io/lidar_bin.hpp"
#include "lcec/pipeline/calibration_options.hpp"
#include "lcec/projection/layout.hpp"
#include "test_data.hpp"
#include "test_helpers.hpp"

namespace {

template <class S>
using Vec4 = Eigen::Matrix<S, 4, 1>;
template <class S>
using Cloud = std::vector<Vec4<S>>;

constexpr int kMargin = 20;

// 160 x 120 camera, f = 100: at 5 m one pixel is 5 cm.
template <class S>
lcec::PinholeCamera<S> real_camera() {
  return lcec::PinholeCamera<S>(S(100), S(100), S(79.5), S(59.5), 160, 120);
}

struct Rect {
  double x0, x1, y0, y1, z;  // view frame (x right, y down), metres
  double shear = 0;          // the sides are x = x0 + shear * y and x = x1 + shear * y
};

// The LiDAR point of the view-frame point p (front-facing: lidar = (z, -x, -y)).
template <class S>
Vec4<S> to_lidar(const Eigen::Vector3d& p) {
  return Vec4<S>(S(p.z()), S(-p.x()), S(-p.y()), S(1));
}

// One ray through every pixel centre (every `row_step`-th row) of the camera enlarged by
// kMargin: it hits the rectangle or else the wall at 20 m.
template <class S>
Cloud<S> scene(const Rect& r, int row_step = 1) {
  const double f = 100, cx = 79.5 + kMargin, cy = 59.5 + kMargin;
  Cloud<S> cloud;
  for (int v = 0; v < 120 + 2 * kMargin; v += row_step) {
    for (int u = 0; u < 160 + 2 * kMargin; ++u) {
      const Eigen::Vector3d ray((u - cx) / f, (v - cy) / f, 1.0);
      const Eigen::Vector3d hit = ray * r.z;
      const bool on_rect = hit.x() >= r.x0 + r.shear * hit.y() && hit.x() <= r.x1 + r.shear * hit.y() && hit.y() >= r.y0 && hit.y() <= r.y1;
      cloud.push_back(to_lidar<S>(ray * (on_rect ? r.z : 20.0)));
    }
  }
  return cloud;
}

// A single foreground point at 3 m on the ray of view pixel (u, v).
template <class S>
Vec4<S> clutter(int u, int v) {
  const double f = 100, cx = 79.5 + kMargin, cy = 59.5 + kMargin;
  return to_lidar<S>(Eigen::Vector3d((u - cx) / f, (v - cy) / f, 1.0) * 3.0);
}

// Rectangle sides at view columns 79 and 118, rows 68..91 (24 rows).
constexpr Rect kCentre{-1.03, 0.97, -0.6, 0.6, 5.0};

template <class S>
// The foreground points themselves (centre_on_gap off), so that they can be compared with the
// cloud; the centring has its own test.
lcec::LidarEdgeOptions options_with_margin(int margin) {
  lcec::LidarEdgeOptions o;
  o.margin_px = margin;
  o.centre_on_gap = false;
  return o;
}

}  // namespace

TEST_CASE_TEMPLATE("lidar_edges: centre_on_gap moves an edge point to the middle of a gapped jump, at its depth", S, float, double) {
  const auto camera = real_camera<S>();
  const lcec::Isometry3<S> T = lcec::front_facing_rotation<S>();
  lcec::LidarEdgeOptions options = options_with_margin<S>(kMargin);
  lcec::LidarEdgeOptions centring = options;
  centring.centre_on_gap = true;

  // One ray per pixel: foreground and background pixels are adjacent, nothing moves.
  const Cloud<S> dense = scene<S>(kCentre);
  const lcec::LidarEdges<S> dense_foreground = lcec::lidar_edges(dense, camera, T, options);
  const lcec::LidarEdges<S> dense_centred = lcec::lidar_edges(dense, camera, T, centring);
  REQUIRE(dense_centred.size() == 48u);
  for (std::size_t k = 0; k < dense_centred.size(); ++k) CHECK(dense_centred.points_lidar[k] == dense_foreground.points_lidar[k]);

  // Every 3rd view column only: two empty pixels across each jump. The left side's first
  // foreground column is 81 (background 78), the right side's last is 117 (background 120).
  Cloud<S> sparse;
  for (const auto& p : dense) {
    Eigen::Matrix<S, 2, 1> uv;
    if (camera.project(T * Eigen::Matrix<S, 3, 1>(p.template head<3>()), uv) &&
        static_cast<int>(std::lround(double(uv.x()))) % 3 == 0) {
      sparse.push_back(p);
    }
  }
  const lcec::LidarEdges<S> foreground = lcec::lidar_edges(sparse, camera, T, options);
  const lcec::LidarEdges<S> centred = lcec::lidar_edges(sparse, camera, T, centring);
  REQUIRE(centred.size() == foreground.size());
  REQUIRE(centred.size() > 0u);
  for (std::size_t k = 0; k < centred.size(); ++k) {
    const double u = double(foreground.pixels[k].x()) - kMargin;  // real-camera column
    const double expected = u < 80 ? u - 1.5 : u + 1.5;           // halfway to the background column
    const Eigen::Matrix<S, 3, 1> p_view = T * centred.points_lidar[k];
    const Eigen::Matrix<S, 3, 1> f_view = T * foreground.points_lidar[k];
    CHECK(double(p_view.z()) == doctest::Approx(double(f_view.z())).epsilon(1e-5));  // same depth
    CHECK(double(centred.pixels[k].x()) - kMargin == doctest::Approx(expected).epsilon(1e-4));
    CHECK(double(centred.pixels[k].y()) == doctest::Approx(double(foreground.pixels[k].y())).epsilon(1e-4));
  }
}

TEST_CASE_TEMPLATE("lidar_edges: a rectangle before a wall gives its two vertical sides, vertical directions, linearity 1", S, float,
                   double) {
  const auto camera = real_camera<S>();
  const lcec::Isometry3<S> T = lcec::front_facing_rotation<S>();
  const Cloud<S> cloud = scene<S>(kCentre);
  const lcec::LidarEdges<S> edges = lcec::lidar_edges(cloud, camera, T, options_with_margin<S>(kMargin));
  REQUIRE(edges.size() == 48u);
  CHECK(edges.detected == 48u);
  CHECK(edges.directions.size() == 48u);
  CHECK(edges.linearity.size() == 48u);
  CHECK(edges.range.size() == 48u);
  CHECK(edges.pixels.size() == 48u);
  CHECK(edges.indices.size() == 48u);
  std::set<std::pair<int, int>> pixels;
  for (std::size_t k = 0; k < edges.size(); ++k) {
    const auto& p = edges.points_lidar[k];
    CHECK(p.x() == doctest::Approx(5.0));  // foreground
    CHECK(p == cloud[static_cast<std::size_t>(edges.indices[k])].template head<3>());
    CHECK(edges.range[k] == doctest::Approx(double(p.norm())));
    const int u = static_cast<int>(std::lround(double(edges.pixels[k].x())));
    const int v = static_cast<int>(std::lround(double(edges.pixels[k].y())));
    CHECK(std::abs(double(edges.pixels[k].x()) - u) < 1e-3);
    pixels.insert({u, v});
    CHECK((u == 79 || u == 118));
    CHECK(v >= 68);
    CHECK(v <= 91);
    CHECK(std::abs(double(edges.directions[k].y())) > 0.95);
    CHECK(double(edges.directions[k].norm()) == doctest::Approx(1.0).epsilon(1e-5));
    CHECK(edges.directions[k].y() > S(0));  // sign convention
    CHECK(double(edges.linearity[k]) > 0.999);
    CHECK(double(edges.linearity[k]) <= 1.0);
    // The view pixel minus the margin is the real camera's projection.
    Eigen::Matrix<S, 2, 1> uv;
    REQUIRE(camera.project(T * p, uv));
    LCEC_CHECK_NEAR(uv, (edges.pixels[k] - Eigen::Matrix<S, 2, 1>::Constant(S(kMargin))).eval(), 1e-3);
  }
  CHECK(pixels.size() == 48u);  // 24 rows x 2 sides, each once
  // Row-major order.
  for (std::size_t k = 1; k < edges.size(); ++k) {
    const auto& a = edges.pixels[k - 1];
    const auto& b = edges.pixels[k];
    CHECK((a.y() < b.y() - S(0.5) || (std::abs(double(a.y() - b.y())) < 0.5 && a.x() < b.x())));
  }

  // Sparse beams (every 3rd row): densification bridges the rows, each beam point once.
  const lcec::LidarEdges<S> sparse = lcec::lidar_edges(scene<S>(kCentre, 3), camera, T, options_with_margin<S>(kMargin));
  CHECK(sparse.size() == 16u);  // rows 69, 72, ..., 90 on both sides
  for (std::size_t k = 0; k < sparse.size(); ++k) {
    const int u = static_cast<int>(std::lround(double(sparse.pixels[k].x())));
    const int v = static_cast<int>(std::lround(double(sparse.pixels[k].y())));
    CHECK((u == 79 || u == 118));
    CHECK(v % 3 == 0);
    CHECK(std::abs(double(sparse.directions[k].y())) > 0.95);
    CHECK(double(sparse.linearity[k]) > 0.999);
  }

  // Any range of points: a std::list gives the same result.
  const std::list<Vec4<S>> list(cloud.begin(), cloud.end());
  const lcec::LidarEdges<S> from_list = lcec::lidar_edges(list, camera, T, options_with_margin<S>(kMargin));
  REQUIRE(from_list.size() == edges.size());
  for (std::size_t k = 0; k < edges.size(); ++k) {
    CHECK(from_list.points_lidar[k] == edges.points_lidar[k]);
    CHECK(from_list.directions[k] == edges.directions[k]);
    CHECK(from_list.indices[k] == edges.indices[k]);
  }
}

TEST_CASE_TEMPLATE("lidar_edges: a slanted side gets its slanted direction", S, float, double) {
  const auto camera = real_camera<S>();
  const lcec::Isometry3<S> T = lcec::front_facing_rotation<S>();
  // Sides x = x0 + 0.5 y: in the image a tangent (1, 2) / sqrt(5), half a pixel per row.
  Rect r = kCentre;
  r.shear = 0.5;
  const lcec::LidarEdges<S> edges = lcec::lidar_edges(scene<S>(r), camera, T, options_with_margin<S>(kMargin));
  REQUIRE(edges.size() == 48u);
  const Eigen::Vector2d expected = Eigen::Vector2d(1, 2).normalized();
  int interior = 0;
  for (std::size_t k = 0; k < edges.size(); ++k) {
    const double v = double(edges.pixels[k].y());
    if (v < 71 || v > 88) continue;  // away from the ends, the neighbourhood is symmetric
    ++interior;
    const Eigen::Vector2d d = edges.directions[k].template cast<double>();
    CHECK(std::abs(d.dot(expected)) > std::cos(3.0 * 3.14159265358979323846 / 180));
    CHECK(d.y() > 0);
    CHECK(double(edges.linearity[k]) > 0.9);
    CHECK(lcec::orientation_bin(d, 8) == 7);  // normal at 153.4 deg
  }
  CHECK(interior == 36);
}

TEST_CASE_TEMPLATE("lidar_edges: the margin makes edges outside the real image count", S, float, double) {
  const auto camera = real_camera<S>();
  const lcec::Isometry3<S> T = lcec::front_facing_rotation<S>();
  // Sides at view columns 19 (real u = -1, outside the real image) and 58 (real u = 38).
  const Cloud<S> cloud = scene<S>(Rect{-4.03, -2.03, -0.6, 0.6, 5.0});
  const lcec::LidarEdges<S> with = lcec::lidar_edges(cloud, camera, T, options_with_margin<S>(kMargin));
  REQUIRE(with.size() == 48u);
  int outside = 0;
  for (std::size_t k = 0; k < with.size(); ++k) {
    const S u_real = with.pixels[k].x() - S(kMargin);
    if (!camera.in_image(Eigen::Matrix<S, 2, 1>(u_real, with.pixels[k].y() - S(kMargin)))) {
      ++outside;
      CHECK(std::lround(double(u_real)) == -1);
    } else {
      CHECK(std::lround(double(u_real)) == 38);
    }
  }
  CHECK(outside == 24);
  // Without the margin the left side is off the view (its border column is rectangle, no jump).
  const lcec::LidarEdges<S> without = lcec::lidar_edges(cloud, camera, T, options_with_margin<S>(0));
  REQUIRE(without.size() == 24u);
  for (std::size_t k = 0; k < without.size(); ++k) CHECK(std::lround(double(without.pixels[k].x())) == 38);
}

TEST_CASE_TEMPLATE("lidar_edges: linearity filter and min_points on clutter", S, float, double) {
  const auto camera = real_camera<S>();
  const lcec::Isometry3<S> T = lcec::front_facing_rotation<S>();
  Cloud<S> cloud = scene<S>(kCentre);
  // Two isolated points (no neighbour within 12 px: linearity 0, direction (0, 1)) and a
  // scattered zig-zag of five (non-collinear, each point's 12-px neighbourhood different, so
  // no linearity ties), all far from the rectangle's sides.
  cloud.push_back(clutter<S>(30, 30));
  cloud.push_back(clutter<S>(170, 30));
  const std::vector<std::pair<int, int>> cluster = {{20, 130}, {25, 135}, {30, 129}, {35, 136}, {40, 131}};
  for (const auto& c : cluster) cloud.push_back(clutter<S>(c.first, c.second));

  lcec::LidarEdgeOptions o = options_with_margin<S>(kMargin);
  const lcec::LidarEdges<S> all = lcec::lidar_edges(cloud, camera, T, o);
  REQUIRE(all.size() == 55u);
  CHECK(all.detected == 55u);
  int sides = 0, isolated = 0, clustered = 0;
  for (std::size_t k = 0; k < all.size(); ++k) {
    const int u = static_cast<int>(std::lround(double(all.pixels[k].x())));
    const double l = double(all.linearity[k]);
    if (u == 79 || u == 118) {
      ++sides;
      CHECK(l > 0.999);
    } else if (all.pixels[k].y() < S(50)) {
      ++isolated;
      CHECK(l == 0.0);
      CHECK(all.directions[k] == Eigen::Matrix<S, 2, 1>(S(0), S(1)));
    } else {
      ++clustered;
      CHECK(l < 0.95);
      CHECK(l > 0.0);
    }
  }
  CHECK(sides == 48);
  CHECK(isolated == 2);
  CHECK(clustered == 5);

  o.min_linearity = 0.95;
  const lcec::LidarEdges<S> straight = lcec::lidar_edges(cloud, camera, T, o);
  CHECK(straight.size() == 48u);
  CHECK(straight.detected == 55u);
  for (std::size_t k = 0; k < straight.size(); ++k) CHECK(double(straight.linearity[k]) >= 0.95);

  o.min_points = 10;  // already met: no change
  CHECK(lcec::lidar_edges(cloud, camera, T, o).size() == 48u);

  o.min_points = 51;  // lowered to the 51st best linearity: the three most linear cluster points join
  const lcec::LidarEdges<S> lowered = lcec::lidar_edges(cloud, camera, T, o);
  CHECK(lowered.size() == 51u);
  std::vector<double> kept_l, dropped_l;
  std::set<int> kept(lowered.indices.begin(), lowered.indices.end());
  for (std::size_t k = 0; k < all.size(); ++k) (kept.count(all.indices[k]) ? kept_l : dropped_l).push_back(double(all.linearity[k]));
  REQUIRE(kept_l.size() == 51u);
  CHECK(*std::min_element(kept_l.begin(), kept_l.end()) >= *std::max_element(dropped_l.begin(), dropped_l.end()));

  o.min_points = 1000;  // more than there are: all of them
  CHECK(lcec::lidar_edges(cloud, camera, T, o).size() == 55u);
  o.min_linearity = 1.0;
  o.min_points = 54;  // the 54th best is one of the two isolated points (linearity 0): both tie, 55 kept
  const lcec::LidarEdges<S> ties = lcec::lidar_edges(cloud, camera, T, o);
  CHECK(ties.size() == 55u);

  // Exactly one neighbour: the direction points along the pair (sign y > 0), linearity 0.
  Cloud<S> pair = scene<S>(kCentre);
  pair.push_back(clutter<S>(155, 143));
  pair.push_back(clutter<S>(150, 140));
  const lcec::LidarEdges<S> with_pair = lcec::lidar_edges(pair, camera, T, options_with_margin<S>(kMargin));
  REQUIRE(with_pair.size() == 50u);
  int found = 0;
  for (std::size_t k = 0; k < with_pair.size(); ++k) {
    if (with_pair.pixels[k].x() < S(140)) continue;
    ++found;
    CHECK(with_pair.linearity[k] == S(0));
    LCEC_CHECK_NEAR(with_pair.directions[k].template cast<double>(), Eigen::Vector2d(5, 3).normalized(), 1e-4);
  }
  CHECK(found == 2);
}

// `count` rays at uniformly random positions of the view enlarged by kMargin (no rows: a
// rosette-like scan), each hitting rectangle r or the wall at 20 m.
template <class S>
Cloud<S> scattered_scene(const Rect& r, int count, std::uint64_t seed) {
  const double f = 100, cx = 79.5 + kMargin, cy = 59.5 + kMargin;
  lcec::Random rng(seed);
  Cloud<S> cloud;
  for (int k = 0; k < count; ++k) {
    const double u = rng.uniform(-0.5, 160 + 2 * kMargin - 0.5), v = rng.uniform(-0.5, 120 + 2 * kMargin - 0.5);
    const Eigen::Vector3d ray((u - cx) / f, (v - cy) / f, 1.0);
    const Eigen::Vector3d hit = ray * r.z;
    const bool on_rect = hit.x() >= r.x0 && hit.x() <= r.x1 && hit.y() >= r.y0 && hit.y() <= r.y1;
    cloud.push_back(to_lidar<S>(ray * (on_rect ? r.z : 20.0)));
  }
  return cloud;
}

TEST_CASE_TEMPLATE("lidar_edges: detection_scale finds the edges of the view scaled by it, at full-resolution positions", S, float, double) {
  // A point per ~16 view pixels, scattered: at full resolution the rows hardly hold two
  // points close enough to compare.
  const Cloud<S> cloud = scattered_scene<S>(kCentre, 2000, 3);
  const auto camera = real_camera<S>();
  const lcec::Isometry3<S> T = lcec::front_facing_rotation<S>();
  lcec::LidarEdgeOptions full;
  full.margin_px = kMargin;
  lcec::LidarEdgeOptions coarse = full;
  coarse.detection_scale = 0.5;
  // The twin: the camera itself halved, with half the margin; the PCA radius is in the
  // detection grid's pixels in both.
  lcec::LidarEdgeOptions halved = full;
  halved.margin_px = kMargin / 2;
  const lcec::LidarEdges<S> found = lcec::lidar_edges(cloud, camera, T, coarse);
  const lcec::LidarEdges<S> twin = lcec::lidar_edges(cloud, camera.scaled(S(0.5)), T, halved);
  REQUIRE(found.size() == twin.size());
  CHECK(found.detected == twin.detected);
  const double tolerance = std::is_same<S, float>::value ? 1e-3 : 1e-9;
  for (std::size_t k = 0; k < found.size(); ++k) {
    CAPTURE(k);
    CHECK(found.indices[k] == twin.indices[k]);
    // Pixel centres kept: u_full + 0.5 = 2 (u_half + 0.5).
    CHECK(std::abs(double(found.pixels[k].x()) - (2.0 * double(twin.pixels[k].x()) + 0.5)) < tolerance * 100);
    CHECK(std::abs(double(found.pixels[k].y()) - (2.0 * double(twin.pixels[k].y()) + 0.5)) < tolerance * 100);
    CHECK((found.points_lidar[k] - twin.points_lidar[k]).norm() < S(tolerance * 10));
    CHECK((found.directions[k] - twin.directions[k]).norm() < S(tolerance * 10));
    CHECK(std::abs(double(found.linearity[k] - twin.linearity[k])) < tolerance * 10);
  }
}

TEST_CASE("lidar_edges: on a scan without rows, detection at half resolution keeps the edge points on the sides") {
  // A point per ~16 view pixels, scattered (10 scans): at full resolution a quarter of the
  // edge points found are off the rectangle's sides (columns 78.5 and 118.5: false jumps
  // between points of different rows); on the half-resolution grid the points are adjacent.
  const auto camera = real_camera<double>();
  const lcec::Isometry3d T = lcec::front_facing_rotation<double>();
  const auto on_sides = [&](double scale) {
    lcec::LidarEdgeOptions o;
    o.margin_px = kMargin;
    o.detection_scale = scale;
    std::size_t found = 0, near_side = 0;
    for (std::uint64_t seed = 0; seed < 10; ++seed) {
      const lcec::LidarEdges<double> edges = lcec::lidar_edges(scattered_scene<double>(kCentre, 2000, seed), camera, T, o);
      found += edges.size();
      for (const Eigen::Vector2d& uv : edges.pixels) near_side += std::min(std::abs(uv.x() - 78.5), std::abs(uv.x() - 118.5)) < 4.0;
    }
    return std::make_pair(found, static_cast<double>(near_side) / static_cast<double>(std::max<std::size_t>(found, 1)));
  };
  const auto [full_found, full_fraction] = on_sides(1.0);
  const auto [half_found, half_fraction] = on_sides(0.5);
  INFO("full resolution: " << full_found << " points, " << full_fraction << " on the sides; half: " << half_found << ", " << half_fraction);
  CHECK(half_found >= 100u);
  CHECK(half_fraction >= 0.9);
  CHECK(half_fraction > full_fraction + 0.05);
}

TEST_CASE("lidar_edges: direction_across_scan_lines keeps the two sides of a thin pole apart on a sparse scan") {
  // A pole before the wall, seen by every 9th row: each row's left and right side points
  // (columns 95 and 104) are 9 px apart, within the 12 px PCA radius; the other side in the
  // next row is 12.7 px away, the same side 9 px.
  const Rect pole{-0.23, 0.27, -2.0, 2.0, 5.0};
  const Cloud<double> cloud = scene<double>(pole, 9);
  const auto camera = real_camera<double>();
  const lcec::Isometry3d T = lcec::front_facing_rotation<double>();
  lcec::LidarEdgeOptions o = options_with_margin<double>(kMargin);
  const lcec::LidarEdges<double> along = lcec::lidar_edges(cloud, camera, T, o);
  o.direction_across_scan_lines = true;
  const lcec::LidarEdges<double> across = lcec::lidar_edges(cloud, camera, T, o);
  REQUIRE(across.size() == along.size());
  REQUIRE(across.size() >= 10u);
  std::size_t bent_along = 0;
  for (std::size_t k = 0; k < across.size(); ++k) {
    CAPTURE(k);
    bent_along += along.linearity[k] < 0.95;
    // Across the rows: the side's own direction, vertical, on a straight run (the ends of
    // the pole have one neighbour: linearity 0 by definition).
    CHECK(std::abs(across.directions[k].x()) < 1e-6);
    if (across.linearity[k] > 0) CHECK(across.linearity[k] > 0.999);
  }
  // Along the rows the PCA mixes in the other side: most points fall below the alignment's
  // linearity filter (0.95).
  CHECK(bent_along >= across.size() / 2);
}

namespace {

// A spinning LiDAR at the view's centre: beams every `step_deg` of elevation from -25 to +25
// deg, 0.2 deg azimuth steps over +-60 deg, all hitting a sphere of 10 m. `skip(beam, azimuth)`
// drops returns (no echo).
template <class Skip>
Cloud<double> spinning_scan(double step_deg, const Skip& skip) {
  Cloud<double> cloud;
  const int beams = static_cast<int>(std::floor(50.0 / step_deg + 1e-9)) + 1;
  for (int b = 0; b < beams; ++b) {
    const double elevation = (-25.0 + b * step_deg) * EIGEN_PI / 180.0;
    for (int a = 0; a <= 600; ++a) {
      const double azimuth_deg = -60.0 + 0.2 * a;
      if (skip(b, azimuth_deg)) continue;
      const double azimuth = azimuth_deg * EIGEN_PI / 180.0;
      // LiDAR frame: x forward, y left, z up.
      cloud.push_back(Vec4<double>(10 * std::cos(elevation) * std::cos(azimuth), 10 * std::cos(elevation) * std::sin(azimuth), 10 * std::sin(elevation), 1));
    }
  }
  return cloud;
}

double scan_line_gap(const Cloud<double>& cloud, double f) {
  const lcec::PinholeCamerad camera(f, f, 199.5, 149.5, 400, 300);
  lcec::LidarEdgeOptions o;
  o.margin_px = 0;
  return lcec::lidar_edges(cloud, camera, lcec::front_facing_rotation<double>(), o).scan_line_gap_deg;
}

}  // namespace

TEST_CASE("lidar_edges: scan_line_gap_deg is the elevation step of a spinning scan, with lines missing too") {
  const auto none = [](int, double) { return false; };
  // The view spans +-34 deg of azimuth at f = 300, where a line's pixel spacing is 1 / cos(34 deg)
  // = 1.2 times the centre's: the elevation step is measured, not the pixel spacing.
  CHECK(scan_line_gap(spinning_scan(2.0, none), 300) == doctest::Approx(2.0).epsilon(0.005));
  CHECK(scan_line_gap(spinning_scan(4.0 / 3.0, none), 300) == doctest::Approx(4.0 / 3.0).epsilon(0.005));
  // 0.4 deg at f = 1000 is 7 px; at f = 300 (2.1 px) the rows' rounding still averages out.
  CHECK(scan_line_gap(spinning_scan(0.4, none), 1000) == doctest::Approx(0.4).epsilon(0.005));
  CHECK(scan_line_gap(spinning_scan(0.4, none), 300) == doctest::Approx(0.4).epsilon(0.01));
  // Every third line without returns left of centre (its neighbours then 4 deg apart there)
  // and the top five lines only on the right: still the step.
  const auto gappy = [](int beam, double azimuth_deg) { return (beam % 3 == 0 && azimuth_deg > 0) || (beam > 20 && azimuth_deg > -10); };
  CHECK(scan_line_gap(spinning_scan(2.0, gappy), 300) == doctest::Approx(2.0).epsilon(0.005));
  // One line: no column holds two points.
  CHECK(std::isnan(scan_line_gap(spinning_scan(60.0, none), 300)));
  // Not measured when not asked for.
  lcec::LidarEdgeOptions o;
  o.margin_px = 0;
  o.measure_scan_line_gap = false;
  const lcec::PinholeCamerad camera(300, 300, 199.5, 149.5, 400, 300);
  CHECK(std::isnan(lcec::lidar_edges(spinning_scan(2.0, none), camera, lcec::front_facing_rotation<double>(), o).scan_line_gap_deg));
}

TEST_CASE("sparse_scan_options: no column jumps, directions across scan lines, the rest as given") {
  lcec::CalibrationOptions given;
  given.matching_rounds = 3;
  const lcec::CalibrationOptions o = lcec::sparse_scan_options(given);
  CHECK(!o.edges.lidar.jumps.vertical_jumps);
  CHECK(o.edges.lidar.direction_across_scan_lines);
  CHECK(o.matching_rounds == 3);
  CHECK_NOTHROW(o.validate());
  CHECK(lcec::CalibrationOptions{}.edges.lidar.jumps.vertical_jumps);
  CHECK(!lcec::CalibrationOptions{}.edges.lidar.direction_across_scan_lines);
}

TEST_CASE("non_repetitive_scan_options: half-resolution LiDAR edges and the edge term, the rest as given") {
  lcec::CalibrationOptions given;
  given.matching_rounds = 3;
  const lcec::CalibrationOptions o = lcec::non_repetitive_scan_options(given);
  CHECK(o.edges.lidar.detection_scale == 0.5);
  CHECK(o.edge_term_weight == 3.0);
  CHECK(o.matching_rounds == 3);
  CHECK_NOTHROW(o.validate());
  CHECK(lcec::CalibrationOptions{}.edges.lidar.detection_scale == 1.0);
}

TEST_CASE("orientation_bin: the normal's bin with image_edges' convention") {
  // Vertical tangent -> horizontal normal -> bin 0, the bin of a horizontal gradient (gx, 0).
  CHECK(lcec::orientation_bin(Eigen::Vector2d(0, 1), 8) == 0);
  CHECK(lcec::orientation_bin(Eigen::Vector2d(0, -1), 8) == 0);
  // Horizontal tangent -> vertical normal (90 deg) -> bin 4 of 8.
  CHECK(lcec::orientation_bin(Eigen::Vector2d(1, 0), 8) == 4);
  CHECK(lcec::orientation_bin(Eigen::Vector2d(-3, 0), 8) == 4);
  // Tangent (1, 1) (45 deg, y down) -> normal (-1, 1): 135 deg -> bin 6; (1, -1) -> normal 45 deg -> bin 2.
  CHECK(lcec::orientation_bin(Eigen::Vector2d(1, 1), 8) == 6);
  CHECK(lcec::orientation_bin(Eigen::Vector2d(1, -1), 8) == 2);
  // Against the gradient-angle formula at many angles: bin(normal angle a) = floor((a + 90/B)/(180/B)) mod B.
  const double pi = 3.14159265358979323846;
  for (const int bins : {1, 4, 8, 12}) {
    for (int i = 0; i < 720; ++i) {
      const double a = (i + 0.25) * 0.5;  // normal angle in degrees, off the bin boundaries
      const Eigen::Vector2d normal(std::cos(a * pi / 180), std::sin(a * pi / 180));
      const Eigen::Vector2d tangent(normal.y(), -normal.x());  // normal = tangent rotated by +90 deg
      const double a180 = std::fmod(a, 180.0);
      const int expected = static_cast<int>(std::floor((a180 + 90.0 / bins) / (180.0 / bins))) % bins;
      CHECK(lcec::orientation_bin(tangent, bins) == expected);
    }
  }
  // Bin 0 spans [-11.25, 11.25) deg of the normal for B = 8.
  const auto at = [&](double a_deg) {
    return lcec::orientation_bin(Eigen::Vector2d(std::sin(a_deg * pi / 180), -std::cos(a_deg * pi / 180)), 8);
  };
  CHECK(at(11.2) == 0);
  CHECK(at(11.3) == 1);
  CHECK(at(-11.2) == 0);
  CHECK(at(168.8) == 0);
  CHECK(at(168.7) == 7);
  // Bad input.
  using lcec::test::contains;
  using lcec::test::message_of;
  CHECK(contains(message_of<lcec::InvalidArgument>([] { lcec::orientation_bin(Eigen::Vector2d(0, 1), 0); }), "bins"));
  CHECK(contains(message_of<lcec::InvalidArgument>([] { lcec::orientation_bin(Eigen::Vector2d(0, 0), 8); }), "tangent"));
  CHECK(contains(message_of<lcec::InvalidArgument>([] {
                   lcec::orientation_bin(Eigen::Vector2d(std::numeric_limits<double>::quiet_NaN(), 1), 8);
                 }),
                 "tangent"));
}

TEST_CASE("lidar_edges: bad input throws InvalidArgument naming it") {
  using lcec::test::contains;
  using lcec::test::message_of;
  const auto camera = real_camera<double>();
  const lcec::Isometry3d T = lcec::front_facing_rotation<double>();
  const Cloud<double> cloud = scene<double>(kCentre, 4);
  const auto with = [&](auto change) {
    lcec::LidarEdgeOptions o;
    change(o);
    return message_of<lcec::InvalidArgument>([&] { lcec::lidar_edges(cloud, camera, T, o); });
  };
  CHECK(contains(with([](lcec::LidarEdgeOptions& o) { o.margin_px = -1; }), "margin_px"));
  CHECK(contains(with([](lcec::LidarEdgeOptions& o) { o.margin_px = 20000; }), "margin_px"));
  CHECK(contains(with([](lcec::LidarEdgeOptions& o) { o.jumps.min_jump = -1; }), "min_jump"));
  CHECK(contains(with([](lcec::LidarEdgeOptions& o) { o.render.z_min = 0; }), "z_min"));
  CHECK(contains(with([](lcec::LidarEdgeOptions& o) { o.direction_neighbours = 1; }), "direction_neighbours"));
  CHECK(contains(with([](lcec::LidarEdgeOptions& o) { o.direction_radius_px = 0; }), "direction_radius_px"));
  CHECK(contains(with([](lcec::LidarEdgeOptions& o) { o.direction_radius_px = std::numeric_limits<double>::infinity(); }),
                 "direction_radius_px"));
  CHECK(contains(with([](lcec::LidarEdgeOptions& o) { o.min_linearity = 1.5; }), "min_linearity"));
  CHECK(contains(with([](lcec::LidarEdgeOptions& o) { o.min_linearity = std::numeric_limits<double>::quiet_NaN(); }), "min_linearity"));
  CHECK(contains(with([](lcec::LidarEdgeOptions& o) { o.min_points = -1; }), "min_points"));
  CHECK(contains(with([](lcec::LidarEdgeOptions& o) { o.detection_scale = 0; }), "detection_scale"));
  CHECK(contains(with([](lcec::LidarEdgeOptions& o) { o.detection_scale = 1.5; }), "detection_scale"));

  const Cloud<double> empty;
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::lidar_edges(empty, camera, T); }), "empty"));
  Cloud<double> nan_cloud = cloud;
  nan_cloud[7].x() = std::numeric_limits<double>::quiet_NaN();
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::lidar_edges(nan_cloud, camera, T); }), "point 7"));
  lcec::Isometry3d bad_T = T;
  bad_T.translation().x() = std::numeric_limits<double>::infinity();
  CHECK(contains(message_of<lcec::InvalidArgument>([&] { lcec::lidar_edges(cloud, camera, bad_T); }), "T_"));
  // A scene with no depth jump: no edge points, not an error.
  const lcec::LidarEdges<double> none = lcec::lidar_edges(scene<double>(Rect{0, 0, 0, 0, -1}), camera, T);
  CHECK(none.size() == 0u);
  CHECK(none.detected == 0u);
}

TEST_CASE("lidar_edges on KITTI raw: edge points per frame, and how many have linearity >= 0.95" * LCEC_REAL_DATA) {
  LCEC_REQUIRE_DATA("kitti_raw_2011_09_26");
  const lcec::FrameSequence sequence = lcec::open_kitti_raw(data_path);
  REQUIRE(sequence.size() >= 1);
  const lcec::PinholeCamerad& camera = sequence.calibration.camera;
  const lcec::Isometry3d T = lcec::front_facing_rotation<double>();
  lcec::LidarEdgeOptions straight;
  straight.min_linearity = 0.95;
  std::size_t total = 0, total_straight = 0;
  for (std::size_t f = 0; f < sequence.size(); ++f) {
    const std::vector<lcec::PointXYZI> cloud = lcec::read_velodyne_bin(sequence.lidar_files[f]);
    const lcec::LidarEdges<double> edges = lcec::lidar_edges(cloud, camera, T, straight);
    const std::size_t n = edges.detected, n_straight = edges.size();
    std::size_t far = 0;
    for (const double r : edges.range) far += r > 20 ? 1 : 0;
    MESSAGE("frame " << sequence.frame_ids[f] << ": " << n << " edge points, " << n_straight << " with linearity >= 0.95 (" << far
                     << " of them beyond 20 m)");
    // Measured: 313-426 edge points a frame, 80-158 of them with linearity >= 0.95 (the first
    // design expected 400-470 and ~100).
    CHECK(n >= 280u);
    CHECK(n <= 480u);
    CHECK(n_straight >= 60u);
    CHECK(n_straight <= 200u);
    total += n;
    total_straight += n_straight;
  }
  MESSAGE("KITTI raw, " << sequence.size() << " frames: " << total << " edge points (" << total / sequence.size() << " a frame), "
                        << total_straight << " with linearity >= 0.95 (" << total_straight / sequence.size() << " a frame)");
}
