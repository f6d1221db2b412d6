// Tests of lcec/projection: the z-buffer renderer against a brute-force twin on hard inputs
// (exact depth ties on an integer grid, points behind the camera, on the image border, far
// away), Renderer reuse, occlusion, bad input, densification, the ground plane and the LiDAR
// edge points.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <doctest/doctest.h>
#include <limits>
#include <string>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/image.hpp"
#include "lcec/core/random.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/projection/densify.hpp"
#include "lcec/projection/ground.hpp"
#include "lcec/projection/lidar_edges.hpp"
#include "lcec/projection/virtual_camera.hpp"
#include "test_helpers.hpp"

namespace {

template <class S>
using Vec4 = Eigen::Matrix<S, 4, 1>;
template <class S>
using Cloud = std::vector<Vec4<S>>;

// 64 x 48 camera whose parameters make the image borders exact in binary: at z = 1 or 2,
// x = -z gives u = -0.5 and x = +z gives u = 63.5 (outside).
template <class S>
lcec::PinholeCamera<S> test_camera() {
  return lcec::PinholeCamera<S>(S(32), S(32), S(31.5), S(23.5), 64, 48);
}

std::uint64_t seed_of(const char* name) {
  std::uint64_t h = 1469598103934665603ULL;
  for (const char* c = name; *c != '\0'; ++c) h = (h ^ static_cast<unsigned char>(*c)) * 1099511628211ULL;
  return h;
}

// Brute force: every point projected with camera.project + in_image, pixel floor(uv + 0.5),
// keep the minimum (float(z), index) per pixel. Returns the index map; counts imaged points.
template <class S, class Camera>
lcec::Image<std::int32_t> brute_force_index(const Cloud<S>& cloud, const Camera& camera, const lcec::Isometry3<S>& T, double z_min,
                                            int& imaged, const std::vector<char>* exclude = nullptr) {
  const int w = camera.width(), h = camera.height();
  lcec::Image<std::int32_t> index(w, h, 1, -1);
  std::vector<float> best(static_cast<std::size_t>(w * h), std::numeric_limits<float>::infinity());
  imaged = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (exclude != nullptr && (*exclude)[i]) continue;
    const Eigen::Matrix<S, 3, 1> p = T.linear() * cloud[i].template head<3>() + T.translation();
    if (!(p.z() > S(z_min))) continue;
    Eigen::Matrix<S, 2, 1> uv;
    if (!camera.project(p, uv) || !camera.in_image(uv)) continue;
    const int px = static_cast<int>(std::floor(uv.x() + S(0.5))), py = static_cast<int>(std::floor(uv.y() + S(0.5)));
    if (px < 0 || py < 0 || px >= w || py >= h) continue;
    ++imaged;
    const float z = static_cast<float>(p.z());
    const std::size_t k = static_cast<std::size_t>(py * w + px);
    if (z < best[k]) {  // strict: on a tie the earlier (lower) index stays
      best[k] = z;
      index(px, py) = static_cast<std::int32_t>(i);
    }
  }
  return index;
}

int count_mismatches(const lcec::Image<std::int32_t>& a, const lcec::Image<std::int32_t>& b) {
  if (a.width() != b.width() || a.height() != b.height()) return -1;
  int bad = 0;
  for (std::size_t i = 0; i < a.size(); ++i) bad += a.data()[i] != b.data()[i] ? 1 : 0;
  return bad;
}

template <class T>
bool images_equal(const lcec::Image<T>& a, const lcec::Image<T>& b) {
  if (a.width() != b.width() || a.height() != b.height() || a.channels() != b.channels()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (!(a.data()[i] == b.data()[i])) return false;
  }
  return true;
}

template <class S>
bool views_equal(const lcec::VirtualView<S>& a, const lcec::VirtualView<S>& b) {
  return images_equal(a.lip, b.lip) && images_equal(a.ldp, b.ldp) && images_equal(a.depth, b.depth) && images_equal(a.index, b.index) &&
         a.depth_min == b.depth_min && a.depth_max == b.depth_max && a.points_imaged == b.points_imaged && a.pixels_filled == b.pixels_filled;
}

// Hard cloud: exact ties on an integer grid (duplicated points and equal depths), points
// behind the camera and closer than z_min, on the image borders, far away, plus random points.
template <class S>
Cloud<S> hard_cloud(lcec::Random& random, int random_points) {
  Cloud<S> cloud;
  for (int copy = 0; copy < 3; ++copy) {
    for (int gy = -3; gy <= 3; ++gy) {
      for (int gx = -4; gx <= 4; ++gx) {
        // z = 2: u = 16 gx / 1 + 31.5 -> pixel centres hit exactly at half-integers + 0.5 offsets
        cloud.push_back(Vec4<S>(S(gx) * S(0.25), S(gy) * S(0.25), S(2), S(copy + 1)));
        cloud.push_back(Vec4<S>(S(gx) * S(0.5), S(gy) * S(0.5), S(4), S(copy)));
      }
    }
  }
  // Behind, at z = 0, closer than z_min.
  cloud.push_back(Vec4<S>(S(0), S(0), S(-3), S(9)));
  cloud.push_back(Vec4<S>(S(0.01), S(0.01), S(0), S(9)));
  cloud.push_back(Vec4<S>(S(0), S(0), S(0.05), S(9)));
  // Borders: u = -0.5 (pixel 0, imaged), u = 63.5 (not imaged), v = -0.5 (row 0), v = 47.5 (not imaged).
  cloud.push_back(Vec4<S>(S(-1), S(0), S(1), S(5)));
  cloud.push_back(Vec4<S>(S(1), S(0), S(1), S(5)));
  cloud.push_back(Vec4<S>(S(0), S(-0.75), S(1), S(5)));
  cloud.push_back(Vec4<S>(S(0), S(0.75), S(1), S(5)));
  cloud.push_back(Vec4<S>(S(-2), S(-1.5), S(2), S(5)));  // corner (-0.5, -0.5)
  // Far away.
  cloud.push_back(Vec4<S>(S(1), S(1), S(1e4), S(1)));
  cloud.push_back(Vec4<S>(S(-1), S(1), S(1e6), S(1)));
  for (int i = 0; i < random_points; ++i) {
    cloud.push_back(Vec4<S>(S(random.uniform(-20, 20)), S(random.uniform(-15, 15)), S(random.uniform(-5, 40)), S(random.uniform(0, 3))));
  }
  // Exact duplicates of random points at later indices (ties resolved by index).
  for (int i = 0; i < random_points / 10; ++i) cloud.push_back(cloud[cloud.size() - 1 - static_cast<std::size_t>(random.below(50))]);
  return cloud;
}

}  // namespace

TEST_CASE_TEMPLATE("render: z-buffer and index map equal a brute-force twin on hard clouds", S, float, double) {
  lcec::Random random(seed_of("render brute force"));
  const auto camera = test_camera<S>();
  for (int trial = 0; trial < 20; ++trial) {
    const Cloud<S> cloud = hard_cloud<S>(random, 2000);
    lcec::Isometry3<S> T = lcec::Isometry3<S>::Identity();
    if (trial % 2 == 1) {  // odd trials: a random small pose (ties only from the duplicates)
      Eigen::Matrix<S, 6, 1> xi;
      for (int k = 0; k < 6; ++k) xi[k] = S(random.uniform(-0.2, 0.2));
      T = lcec::se3_exp(xi);
    }
    const lcec::VirtualView<S> view = lcec::render(cloud, camera, T);
    int imaged = 0;
    const lcec::Image<std::int32_t> expected = brute_force_index(cloud, camera, T, 0.1, imaged);
    CHECK_MESSAGE(count_mismatches(view.index, expected) == 0, "trial " << trial);
    CHECK(view.points_imaged == imaged);
    int filled = 0;
    float dmin = std::numeric_limits<float>::infinity(), dmax = 0;
    for (int y = 0; y < 48; ++y) {
      for (int x = 0; x < 64; ++x) {
        const std::int32_t i = view.index(x, y);
        if (i < 0) {
          CHECK(view.depth(x, y) == 0.0f);
          CHECK(view.ldp(x, y) == 0.0f);
          CHECK(view.lip(x, y) == 0.0f);
          continue;
        }
        ++filled;
        const Eigen::Matrix<S, 3, 1> p = T.linear() * cloud[static_cast<std::size_t>(i)].template head<3>() + T.translation();
        // The renderer's z and this Eigen product may differ in the last bit (summation order).
        CHECK(std::abs(view.depth(x, y) - static_cast<float>(p.z())) <= 2e-6f * std::abs(static_cast<float>(p.z())));
        dmin = std::min(dmin, view.depth(x, y));
        dmax = std::max(dmax, view.depth(x, y));
        CHECK(view.ldp(x, y) >= 0.0f);
        CHECK(view.ldp(x, y) <= 1.0f);
        CHECK(view.lip(x, y) >= 0.0f);
        CHECK(view.lip(x, y) <= 1.0f);
      }
    }
    CHECK(view.pixels_filled == filled);
    CHECK(view.depth_min == S(dmin));
    CHECK(view.depth_max == S(dmax));
    if (trial == 0) {
      // Borders at identity: u = -0.5 -> column 0 (depth 1), v = -0.5 -> row 0, corner -> (0, 0).
      CHECK(view.depth(0, 24) == 1.0f);
      CHECK(view.depth(32, 0) == 1.0f);
      CHECK(view.depth(0, 0) == 2.0f);
      // Exact ties: the grid point at (0, 0, 2) exists 3 times; the first copy wins.
      CHECK(view.index(32, 24) >= 0);
      CHECK(view.index(32, 24) == 2 * (3 * 9 + 4));
    }
  }
}

TEST_CASE_TEMPLATE("render: the generic (distorted) camera path equals the brute-force twin", S, float, double) {
  lcec::Random random(seed_of("render distorted"));
  lcec::RadTanDistortion<S> d;
  d.k1 = S(-0.05);
  d.k2 = S(0.01);
  d.p1 = S(0.001);
  const lcec::PinholeCamera<S> camera(S(32), S(32), S(31.5), S(23.5), 64, 48, d);
  for (int trial = 0; trial < 5; ++trial) {
    const Cloud<S> cloud = hard_cloud<S>(random, 3000);
    const lcec::VirtualView<S> view = lcec::render(cloud, camera, lcec::Isometry3<S>::Identity());
    int imaged = 0;
    const lcec::Image<std::int32_t> expected = brute_force_index(cloud, camera, lcec::Isometry3<S>::Identity(), 0.1, imaged);
    CHECK(count_mismatches(view.index, expected) == 0);
    CHECK(view.points_imaged == imaged);
  }
}

TEST_CASE_TEMPLATE("render: a reused Renderer equals fresh renders exactly", S, float, double) {
  lcec::Random random(seed_of("renderer reuse"));
  const auto camera = test_camera<S>();
  const lcec::PinholeCamera<S> big(S(60), S(60), S(50), S(40), 101, 81);
  lcec::Renderer<S> renderer;
  for (int trial = 0; trial < 12; ++trial) {
    const Cloud<S> cloud = hard_cloud<S>(random, 200 + 700 * (trial % 4));  // sizes differ
    Eigen::Matrix<S, 6, 1> xi;
    for (int k = 0; k < 6; ++k) xi[k] = S(random.uniform(-0.3, 0.3));
    const lcec::Isometry3<S> T = lcec::se3_exp(xi);
    const lcec::PinholeCamera<S>& cam = trial % 5 == 4 ? big : camera;  // and sizes change
    const lcec::VirtualView<S>& reused = renderer.render(cloud, cam, T);
    const lcec::VirtualView<S> fresh = lcec::render(cloud, cam, T);
    CHECK_MESSAGE(views_equal(reused, fresh), "trial " << trial);
  }
}

TEST_CASE_TEMPLATE("render: a wall at 10 m renders depth 10, a box in front occludes it", S, float, double) {
  const auto camera = test_camera<S>();
  Cloud<S> cloud;
  // Wall z = 10 sampled 4x denser than the pixels over the whole view.
  for (int iy = -4 * 30; iy <= 4 * 30; ++iy) {
    for (int ix = -4 * 40; ix <= 4 * 40; ++ix) cloud.push_back(Vec4<S>(S(ix) * S(10) / S(128), S(iy) * S(10) / S(128), S(10), S(1)));
  }
  const std::size_t wall_points = cloud.size();
  lcec::Renderer<S> renderer;
  const lcec::VirtualView<S> wall = renderer.render(cloud, camera, lcec::Isometry3<S>::Identity());
  CHECK(wall.pixels_filled == 64 * 48);
  for (int y = 0; y < 48; ++y) {
    for (int x = 0; x < 64; ++x) REQUIRE(wall.depth(x, y) == 10.0f);
  }
  CHECK(wall.depth_min == S(10));
  CHECK(wall.depth_max == S(10));
  // Box face at z = 5 covering x, y in [-1, 1] -> u in [31.5 - 6.4, 31.5 + 6.4].
  for (int iy = -40; iy <= 40; ++iy) {
    for (int ix = -40; ix <= 40; ++ix) cloud.push_back(Vec4<S>(S(ix) / S(40), S(iy) / S(40), S(5), S(3)));
  }
  const lcec::VirtualView<S>& occluded = renderer.render(cloud, camera, lcec::Isometry3<S>::Identity());
  int box_pixels = 0;
  for (int y = 0; y < 48; ++y) {
    for (int x = 0; x < 64; ++x) {
      const bool inside = x >= 26 && x <= 37 && y >= 18 && y <= 29;  // strictly inside the box's image
      const bool outside = x < 25 || x > 38 || y < 17 || y > 30;
      if (inside) {
        CHECK(occluded.depth(x, y) == 5.0f);
        CHECK(static_cast<std::size_t>(occluded.index(x, y)) >= wall_points);
        CHECK(occluded.lip(x, y) == 1.0f);
      }
      if (outside) {
        CHECK(occluded.depth(x, y) == 10.0f);
        CHECK(static_cast<std::size_t>(occluded.index(x, y)) < wall_points);
        CHECK(occluded.ldp(x, y) == 1.0f);
        CHECK(occluded.lip(x, y) == doctest::Approx(1.0 / 3.0));
      }
      box_pixels += occluded.depth(x, y) == 5.0f ? 1 : 0;
    }
  }
  CHECK(box_pixels >= 12 * 12);
  CHECK(occluded.depth_min == S(5));
}

TEST_CASE_TEMPLATE("render: bad input throws InvalidArgument naming it", S, float, double) {
  const auto camera = test_camera<S>();
  lcec::Renderer<S> renderer;
  Cloud<S> cloud(20, Vec4<S>(S(0), S(0), S(5), S(1)));
  const lcec::VirtualView<S> good = lcec::render(cloud, camera, lcec::Isometry3<S>::Identity());
  cloud[7].x() = std::numeric_limits<S>::quiet_NaN();
  std::string message = lcec::test::message_of<lcec::InvalidArgument>([&] { renderer.render(cloud, camera, lcec::Isometry3<S>::Identity()); });
  CHECK_MESSAGE(lcec::test::contains(message, "point 7"), message);
  cloud[7].x() = S(0);
  cloud[13].w() = std::numeric_limits<S>::infinity();
  message = lcec::test::message_of<lcec::InvalidArgument>([&] { renderer.render(cloud, camera, lcec::Isometry3<S>::Identity()); });
  CHECK_MESSAGE(lcec::test::contains(message, "point 13"), message);
  cloud[13].w() = S(1);
  cloud[3].z() = -std::numeric_limits<S>::infinity();  // behind the camera, still rejected
  message = lcec::test::message_of<lcec::InvalidArgument>([&] { renderer.render(cloud, camera, lcec::Isometry3<S>::Identity()); });
  CHECK_MESSAGE(lcec::test::contains(message, "point 3"), message);
  cloud[3].z() = S(5);
  // The renderer stays usable after a throw.
  CHECK(views_equal(renderer.render(cloud, camera, lcec::Isometry3<S>::Identity()), good));

  const Cloud<S> empty;
  message = lcec::test::message_of<lcec::InvalidArgument>([&] { lcec::render(empty, camera, lcec::Isometry3<S>::Identity()); });
  CHECK(lcec::test::contains(message, "empty"));
  lcec::RenderOptions options;
  options.z_min = 0;
  message = lcec::test::message_of<lcec::InvalidArgument>([&] { lcec::render(cloud, camera, lcec::Isometry3<S>::Identity(), options); });
  CHECK(lcec::test::contains(message, "z_min"));
  lcec::Isometry3<S> T = lcec::Isometry3<S>::Identity();
  T.translation().x() = std::numeric_limits<S>::quiet_NaN();
  message = lcec::test::message_of<lcec::InvalidArgument>([&] { lcec::render(cloud, camera, T); });
  CHECK(lcec::test::contains(message, "T_virtual_lidar"));
  const std::vector<char> short_mask(3, 0);
  message = lcec::test::message_of<lcec::InvalidArgument>(
      [&] { renderer.render(cloud, camera, lcec::Isometry3<S>::Identity(), lcec::RenderOptions{}, short_mask); });
  CHECK(lcec::test::contains(message, "exclude"));
}

TEST_CASE("render: an exclude mask skips points and keeps the cloud's indices") {
  lcec::Random random(seed_of("render exclude"));
  const auto camera = test_camera<double>();
  const Cloud<double> cloud = hard_cloud<double>(random, 3000);
  std::vector<char> exclude(cloud.size(), 0);
  for (std::size_t i = 0; i < cloud.size(); ++i) exclude[i] = random.below(3) == 0 ? 1 : 0;
  lcec::Renderer<double> renderer;
  const lcec::VirtualView<double>& view = renderer.render(cloud, camera, lcec::Isometry3d::Identity(), lcec::RenderOptions{}, exclude);
  int imaged = 0;
  const lcec::Image<std::int32_t> expected = brute_force_index(cloud, camera, lcec::Isometry3d::Identity(), 0.1, imaged, &exclude);
  CHECK(count_mismatches(view.index, expected) == 0);
  CHECK(view.points_imaged == imaged);
}

TEST_CASE("render: PCL-like structs with float members and a float camera") {
  struct P {
    float x, y, z, intensity;
  };
  std::vector<P> cloud = {{0, 0, 2, 0.5f}, {0, 0, 1, 0.25f}, {1, 0, 2, 1.0f}};
  const lcec::VirtualViewf view = lcec::render(cloud, test_camera<float>(), lcec::Isometry3f::Identity());
  CHECK(view.index(32, 24) == 1);  // (0, 0, 1) is nearer
  CHECK(view.index(48, 24) == 2);  // u = 32 * 0.5 + 31.5 = 47.5 -> pixel 48 (round half up)
  CHECK(view.lip(48, 24) == 1.0f);
  CHECK(view.lip(32, 24) == 0.25f);
  CHECK(view.points_imaged == 3);
  CHECK(view.pixels_filled == 2);
}

namespace {

// A view with the given depth per pixel (0 = empty); index = pixel number where filled,
// lip = depth / 100.
lcec::VirtualViewd manual_view(int w, int h, const std::vector<std::pair<int, int>>& pixels, const std::vector<float>& depths) {
  lcec::VirtualViewd view;
  view.lip = lcec::Image<float>(w, h, 1, 0.0f);
  view.ldp = lcec::Image<float>(w, h, 1, 0.0f);
  view.depth = lcec::Image<float>(w, h, 1, 0.0f);
  view.index = lcec::Image<std::int32_t>(w, h, 1, -1);
  for (std::size_t k = 0; k < pixels.size(); ++k) {
    const auto [x, y] = pixels[k];
    view.depth(x, y) = depths[k];
    view.lip(x, y) = depths[k] / 100.0f;
    view.index(x, y) = y * w + x;
  }
  return view;
}

// Rows `rows` of a w-wide view filled with depth `depth_of_row(row)`.
template <class F>
lcec::VirtualViewd rows_view(int w, int h, const std::vector<int>& rows, F depth_of_row) {
  std::vector<std::pair<int, int>> pixels;
  std::vector<float> depths;
  for (const int y : rows) {
    for (int x = 0; x < w; ++x) {
      pixels.emplace_back(x, y);
      depths.push_back(depth_of_row(y));
    }
  }
  return manual_view(w, h, pixels, depths);
}

}  // namespace

TEST_CASE("densify: fills a 3-px gap between equal-depth rows, never across a 50 % jump") {
  const lcec::VirtualViewd view = rows_view(5, 20, {2, 6, 10, 19}, [](int y) { return y < 8 ? 10.0f : (y < 15 ? 15.0f : 16.0f); });
  const lcec::Image<float> dense = lcec::densify_depth(view);
  for (int x = 0; x < 5; ++x) {
    for (int y = 3; y <= 5; ++y) CHECK(dense(x, y) == doctest::Approx(10.0).epsilon(1e-6));  // 3-px gap, equal depths
    for (int y = 7; y <= 9; ++y) CHECK(dense(x, y) == 0.0f);                                  // 10 -> 15: 50 % jump
    for (int y = 11; y <= 18; ++y) CHECK(dense(x, y) == doctest::Approx(1.0 / (1.0 / 15 + (y - 10) / 9.0 * (1.0 / 16 - 1.0 / 15))).epsilon(1e-6));
    CHECK(dense(x, 2) == 10.0f);  // original pixels kept
    CHECK(dense(x, 0) == 0.0f);   // nothing above the first beam
  }
  const lcec::Image<float> lip = lcec::densify_intensity(view);
  for (int x = 0; x < 5; ++x) {
    CHECK(lip(x, 4) == doctest::Approx(0.1));
    CHECK(lip(x, 8) == 0.0f);
    CHECK(lip(x, 14) == doctest::Approx(0.15 + (4.0 / 9.0) * 0.01).epsilon(1e-6));
  }
}

TEST_CASE("densify: gap limit, inverse-depth interpolation, 1-px horizontal fill, options") {
  // Gap of 9 > 8 px is not filled; of 8 is.
  const lcec::VirtualViewd far_rows = rows_view(3, 30, {0, 10, 19}, [](int) { return 20.0f; });
  const lcec::Image<float> dense = lcec::densify_depth(far_rows);
  CHECK(dense(1, 5) == 0.0f);
  CHECK(dense(1, 15) == doctest::Approx(20.0));
  // 10 % jump, 1-px gap: inverse-depth midpoint 2 / (1/10 + 1/11).
  const lcec::VirtualViewd near_rows = rows_view(3, 3, {0, 2}, [](int y) { return y == 0 ? 10.0f : 11.0f; });
  CHECK(lcec::densify_depth(near_rows)(1, 1) == doctest::Approx(2.0 / (0.1 + 1.0 / 11.0)).epsilon(1e-6));
  // Horizontal: single-pixel holes between compatible neighbours are filled; 2-px holes and
  // holes across a jump are not.
  const lcec::VirtualViewd row = manual_view(8, 1, {{0, 0}, {2, 0}, {5, 0}, {6, 0}, {7, 0}}, {10.0f, 10.0f, 10.0f, 30.0f, 30.0f});
  const lcec::Image<float> filled = lcec::densify_depth(row);
  CHECK(filled(1, 0) == doctest::Approx(10.0));
  CHECK(filled(3, 0) == 0.0f);
  CHECK(filled(4, 0) == 0.0f);
  lcec::DensifyOptions no_horizontal;
  no_horizontal.horizontal_fill = false;
  CHECK(lcec::densify_depth(row, no_horizontal)(1, 0) == 0.0f);
  lcec::DensifyOptions bad;
  bad.max_gap_px = -1;
  CHECK(lcec::test::contains(lcec::test::message_of<lcec::InvalidArgument>([&] { lcec::densify_depth(row, bad); }), "max_gap_px"));
}

TEST_CASE("dilate: fills only empty pixels, max or foreground") {
  lcec::Image<float> image(5, 5, 1, 0.0f);
  image(2, 2) = 7.0f;
  image(3, 2) = 3.0f;
  const lcec::Image<float> out = lcec::dilate(image, 1);
  CHECK(out(1, 1) == 7.0f);
  CHECK(out(4, 3) == 3.0f);
  CHECK(out(3, 2) == 3.0f);  // non-empty kept
  CHECK(out(0, 0) == 0.0f);  // out of reach
  const lcec::Image<float> fg = lcec::dilate(image, 1, lcec::DilateMode::min_nonzero);
  CHECK(fg(3, 3) == 3.0f);
  CHECK(fg(1, 1) == 7.0f);
  CHECK(fg(0, 4) == 0.0f);
}

TEST_CASE_TEMPLATE("ground: plane found on ground + walls within 1 cm / 0.5 deg, inlier mask exact away from the junction", S, float, double) {
  lcec::Random random(seed_of("ground plane"));
  // Ground tilted 2 deg about x, 1 deg about y, 1.73 m below the sensor; noise +-3 cm.
  const Eigen::Vector3d normal_true =
      (Eigen::AngleAxisd(2.0 * M_PI / 180, Eigen::Vector3d::UnitX()) * Eigen::AngleAxisd(1.0 * M_PI / 180, Eigen::Vector3d::UnitY()) *
       Eigen::Vector3d::UnitZ())
          .normalized();
  const double offset_true = 1.73;
  std::vector<Eigen::Vector4f> cloud;
  std::vector<int> truth;  // 1 ground, 0 clearly off (> 0.3 m above), -1 near the junction
  const auto ground_z = [&](double x, double y) { return -(offset_true + normal_true.x() * x + normal_true.y() * y) / normal_true.z(); };
  for (int i = 0; i < 6000; ++i) {
    const double x = random.uniform(-30, 30), y = random.uniform(-30, 30);
    const double z = ground_z(x, y) + random.uniform(-0.03, 0.03) / normal_true.z();
    cloud.emplace_back(float(x), float(y), float(z), 0.5f);
    truth.push_back(1);
  }
  for (int i = 0; i < 5000; ++i) {  // walls x = 12 and y = -8, from the ground up to 4 m
    const bool front = i % 2 == 0;
    const double a = random.uniform(-30, 30), h = random.uniform(0, 6);
    const double x = front ? 12.0 : a, y = front ? a : -8.0;
    const double z = ground_z(x, y) + h;
    cloud.emplace_back(float(x), float(y), float(z), 0.5f);
    truth.push_back(h > 0.3 ? 0 : -1);
  }
  for (int i = 0; i < 1500; ++i) {  // clutter above the ground
    const double x = random.uniform(-20, 20), y = random.uniform(-20, 20);
    cloud.emplace_back(float(x), float(y), float(ground_z(x, y) + random.uniform(0.5, 2.5)), 0.5f);
    truth.push_back(0);
  }
  const lcec::GroundPlane<S> plane = lcec::fit_ground_plane<S>(cloud);
  REQUIRE_MESSAGE(plane.ok(), plane.reason);
  const double angle = std::acos(std::min(1.0, plane.normal.template cast<double>().dot(normal_true))) * 180 / M_PI;
  CHECK(angle < 0.5);
  CHECK(std::abs(double(plane.offset) - offset_true) < 0.01);
  CHECK(std::abs(double(plane.normal.norm()) - 1) < 1e-5);
  REQUIRE(plane.inlier_mask.size() == cloud.size());
  int wrong = 0, counted = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (truth[i] < 0) continue;
    wrong += (plane.inlier_mask[i] != 0) != (truth[i] == 1) ? 1 : 0;
    counted += plane.inlier_mask[i] ? 1 : 0;
  }
  CHECK(wrong == 0);
  CHECK(plane.num_inliers >= counted);
  // Same seed, same answer.
  const lcec::GroundPlane<S> again = lcec::fit_ground_plane<S>(cloud);
  CHECK(again.inlier_mask == plane.inlier_mask);
}

TEST_CASE("ground: too few points, no upright plane, bad input") {
  const std::vector<Eigen::Vector3d> two = {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0)};
  const lcec::GroundPlane<double> few = lcec::fit_ground_plane(two);
  CHECK_FALSE(few.ok());
  CHECK(lcec::test::contains(few.reason, "at least 3"));
  std::vector<Eigen::Vector3d> wall;  // only a vertical plane: the up prior rejects it
  lcec::Random random(seed_of("ground wall"));
  for (int i = 0; i < 500; ++i) wall.emplace_back(5.0, random.uniform(-5, 5), random.uniform(-2, 2));
  const lcec::GroundPlane<double> none = lcec::fit_ground_plane(wall);
  CHECK_FALSE(none.ok());
  CHECK_FALSE(none.reason.empty());
  lcec::GroundOptions free_tilt;
  free_tilt.up_prior = false;
  const lcec::GroundPlane<double> vertical = lcec::fit_ground_plane(wall, free_tilt);
  REQUIRE(vertical.ok());
  CHECK(std::abs(vertical.normal.x()) == doctest::Approx(1.0));
  CHECK(vertical.num_inliers == 500);
  wall[42].y() = std::numeric_limits<double>::quiet_NaN();
  CHECK(lcec::test::contains(lcec::test::message_of<lcec::InvalidArgument>([&] { lcec::fit_ground_plane(wall); }), "point 42"));
  const std::vector<Eigen::Vector3d> empty;
  CHECK(lcec::test::contains(lcec::test::message_of<lcec::InvalidArgument>([&] { lcec::fit_ground_plane(empty); }), "empty"));
  lcec::GroundOptions bad;
  bad.distance = -1;
  CHECK(lcec::test::contains(lcec::test::message_of<lcec::InvalidArgument>([&] { lcec::fit_ground_plane(two, bad); }), "distance"));
}

TEST_CASE_TEMPLATE("lidar edges: a depth step gives the foreground points of the step column", S, float, double) {
  const auto camera = test_camera<S>();
  // One point at each pixel centre: columns < 40 at 10 m, columns >= 40 at 5 m (foreground),
  // and a small step (10 -> 10.5 m, below max(0.1 z, 0.3)) at column 20.
  Cloud<S> cloud;
  std::vector<std::int32_t> point_of_pixel(64 * 48, -1);
  for (int y = 0; y < 48; ++y) {
    for (int x = 0; x < 64; ++x) {
      const S z = x >= 40 ? S(5) : (x >= 20 ? S(10.5) : S(10));
      point_of_pixel[static_cast<std::size_t>(y * 64 + x)] = static_cast<std::int32_t>(cloud.size());
      cloud.push_back(Vec4<S>((S(x) - S(31.5)) / S(32) * z, (S(y) - S(23.5)) / S(32) * z, z, S(1)));
    }
  }
  const lcec::VirtualView<S> view = lcec::render(cloud, camera, lcec::Isometry3<S>::Identity());
  REQUIRE(view.pixels_filled == 64 * 48);
  const std::vector<lcec::EdgePoint<S>> edges = lcec::lidar_edge_points(view);
  REQUIRE(edges.size() == 48u);
  for (int y = 0; y < 48; ++y) {
    const lcec::EdgePoint<S>& e = edges[static_cast<std::size_t>(y)];
    CHECK(e.pixel.x() == S(40));
    CHECK(e.pixel.y() == S(y));
    CHECK(e.depth == S(5));
    CHECK(e.index == point_of_pixel[static_cast<std::size_t>(y * 64 + 40)]);
  }
  // The same step seen by every 4th row only: after densification the foreground pixel of an
  // interpolated row traces back to the nearest beam's point; each point once.
  Cloud<S> beams;
  for (const auto& p : cloud) {
    const S v = S(32) * p.y() / p.z() + S(23.5);
    if (static_cast<int>(std::lround(double(v))) % 4 == 0) beams.push_back(p);
  }
  const lcec::VirtualView<S> sparse = lcec::render(beams, camera, lcec::Isometry3<S>::Identity());
  const std::vector<lcec::EdgePoint<S>> sparse_edges = lcec::lidar_edge_points(sparse);
  CHECK(sparse_edges.size() == 12u);
  for (const auto& e : sparse_edges) {
    CHECK(e.pixel.x() == S(40));
    CHECK(int(e.pixel.y()) % 4 == 0);
    CHECK(sparse.index(40, int(e.pixel.y())) == e.index);
  }
  lcec::EdgeOptions no_densify;
  no_densify.densify = false;
  CHECK(lcec::lidar_edge_points(sparse, no_densify).size() == 12u);
  lcec::EdgeOptions bad;
  bad.min_jump = -1;
  CHECK(lcec::test::contains(lcec::test::message_of<lcec::InvalidArgument>([&] { lcec::lidar_edge_points(view, bad); }), "min_jump"));
  bad = lcec::EdgeOptions{};
  bad.max_horizontal_gap_px = -2;
  CHECK(lcec::test::contains(lcec::test::message_of<lcec::InvalidArgument>([&] { lcec::lidar_edge_points(view, bad); }),
                             "max_horizontal_gap_px"));

  // Points every 3rd column (two empty pixels between them, as on a real scan's rows): the
  // step is found with the default gap of 2, and not when only adjacent pixels are compared.
  Cloud<S> columns;
  for (const auto& p : cloud) {
    const S u = S(32) * p.x() / p.z() + S(31.5);
    if (static_cast<int>(std::lround(double(u))) % 3 == 1) columns.push_back(p);
  }
  const lcec::VirtualView<S> sparse_columns = lcec::render(columns, camera, lcec::Isometry3<S>::Identity());
  lcec::EdgeOptions adjacent_only;
  adjacent_only.densify = false;
  adjacent_only.max_horizontal_gap_px = 0;
  CHECK(lcec::lidar_edge_points(sparse_columns, adjacent_only).empty());
  adjacent_only.max_horizontal_gap_px = 2;
  const std::vector<lcec::EdgePoint<S>> gap_edges = lcec::lidar_edge_points(sparse_columns, adjacent_only);
  REQUIRE(gap_edges.size() == 48u);
  for (const auto& e : gap_edges) CHECK(e.pixel.x() == S(40));  // the first foreground column (40 % 3 == 1)
}

TEST_CASE_TEMPLATE("lidar edges: column jumps find a horizontal edge, with its row across the gap; ground-like ramps are not edges", S, float,
                   double) {
  const auto camera = test_camera<S>();
  // Every 4th row holds points (beams): rows < 24 at 20 m (background), rows >= 24 at 5 m (a
  // box whose top edge lies between rows 20 and 24). Rows are compared across 3 empty pixels.
  Cloud<S> cloud;
  for (int y = 0; y < 48; y += 4) {
    for (int x = 0; x < 64; ++x) {
      const S z = y >= 24 ? S(5) : S(20);
      cloud.push_back(Vec4<S>((S(x) - S(31.5)) / S(32) * z, (S(y) - S(23.5)) / S(32) * z, z, S(1)));
    }
  }
  const lcec::VirtualView<S> view = lcec::render(cloud, camera, lcec::Isometry3<S>::Identity());
  lcec::EdgeOptions options;
  options.densify = false;
  CHECK(lcec::lidar_edge_points(view, options).empty());  // no row jump at all
  options.vertical_jumps = true;
  const std::vector<lcec::EdgePoint<S>> edges = lcec::lidar_edge_points(view, options);
  REQUIRE(edges.size() == 64u);
  for (int x = 0; x < 64; ++x) {
    const lcec::EdgePoint<S>& e = edges[static_cast<std::size_t>(x)];
    CHECK(e.pixel.x() == S(x));
    CHECK(e.pixel.y() == S(24));        // the foreground (box) beam
    CHECK(e.background_y == S(20));     // the background beam across the gap
    CHECK(e.background_x == S(x));
    CHECK(e.depth == S(5));
  }
  // A 2-empty-pixel limit no longer bridges the 3 px between beams (the automatic limit does).
  options.max_vertical_gap_px = 2;
  CHECK(lcec::lidar_edge_points(view, options).empty());
  options.max_vertical_gap_px = -1;

  // A ramp whose depth grows by 40 % per beam (ground seen far away): below the default
  // relative threshold of 1.0, found at 0.3.
  Cloud<S> ramp;
  S z = 4;
  for (int y = 44; y >= 0; y -= 4, z *= S(1.4)) {
    for (int x = 0; x < 64; ++x) ramp.push_back(Vec4<S>((S(x) - S(31.5)) / S(32) * z, (S(y) - S(23.5)) / S(32) * z, z, S(1)));
  }
  const lcec::VirtualView<S> ramp_view = lcec::render(ramp, camera, lcec::Isometry3<S>::Identity());
  CHECK(lcec::lidar_edge_points(ramp_view, options).empty());
  options.vertical_relative_jump = 0.3;
  CHECK(lcec::lidar_edge_points(ramp_view, options).size() == 11u * 64u);  // every beam but the farthest is a foreground

  lcec::EdgeOptions bad;
  bad.vertical_relative_jump = -1;
  CHECK(lcec::test::contains(lcec::test::message_of<lcec::InvalidArgument>([&] { lcec::lidar_edge_points(view, bad); }), "vertical_relative_jump"));
  bad = lcec::EdgeOptions{};
  bad.max_vertical_gap_px = -3;
  CHECK(lcec::test::contains(lcec::test::message_of<lcec::InvalidArgument>([&] { lcec::lidar_edge_points(view, bad); }), "max_vertical_gap_px"));
}
