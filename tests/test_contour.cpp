// Outer contour by border following (lcec/segmentation/contour.hpp).
//
// Oracles: the chain property (consecutive points are distinct 8-neighbours, cyclically),
// every contour pixel lies in the mask and has a background 4-neighbour, and for simply
// connected shapes the set of contour pixels equals a brute-force set: the mask pixels with
// a background 4-neighbour. Exact integer comparisons unless stated.

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <doctest/doctest.h>
#include <set>
#include <utility>
#include <vector>

#include "lcec/core/random.hpp"
#include "lcec/segmentation/contour.hpp"
#include "lcec/segmentation/mask.hpp"
#include "test_helpers.hpp"

namespace {

using lcec::Mask;
using Contour = std::vector<Eigen::Vector2i>;
using PixelSet = std::set<std::pair<int, int>>;

PixelSet as_set(const Contour& contour) {
  PixelSet s;
  for (const auto& p : contour) s.insert({p.x(), p.y()});
  return s;
}

bool has_background_4_neighbour(const Mask& m, int x, int y) {
  return !m.contains(x + 1, y) || !m.contains(x - 1, y) || !m.contains(x, y + 1) || !m.contains(x, y - 1);
}

/// Brute force: every mask pixel with a background 4-neighbour (pixels outside the box are
/// background).
PixelSet brute_boundary(const Mask& m) {
  PixelSet s;
  for (int y = m.box.y; y < m.box.y + m.box.height; ++y) {
    for (int x = m.box.x; x < m.box.x + m.box.width; ++x) {
      if (m.contains(x, y) && has_background_4_neighbour(m, x, y)) s.insert({x, y});
    }
  }
  return s;
}

/// Twice the signed area (shoelace) in image coordinates; > 0 = clockwise on screen.
long long shoelace2(const Contour& c) {
  long long s = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const auto& a = c[i];
    const auto& b = c[(i + 1) % c.size()];
    s += static_cast<long long>(a.x()) * b.y() - static_cast<long long>(b.x()) * a.y();
  }
  return s;
}

/// Checks the chain property and that every point is a mask pixel with a background
/// 4-neighbour.
void check_chain(const Mask& m, const Contour& c) {
  REQUIRE(!c.empty());
  for (std::size_t i = 0; i < c.size(); ++i) {
    const auto& p = c[i];
    CHECK_MESSAGE(m.contains(p.x(), p.y()), "contour point " << i << " (" << p.x() << ", " << p.y() << ") not in the mask");
    CHECK_MESSAGE(has_background_4_neighbour(m, p.x(), p.y()), "contour point " << i << " is interior");
    if (c.size() < 2) continue;
    const auto& q = c[(i + 1) % c.size()];
    const int dx = std::abs(q.x() - p.x()), dy = std::abs(q.y() - p.y());
    CHECK_MESSAGE(std::max(dx, dy) == 1, "points " << i << " and " << (i + 1) % c.size() << " are not 8-neighbours: (" << p.x() << ", "
                                                    << p.y() << ") -> (" << q.x() << ", " << q.y() << ")");
  }
}

/// The top-left-most pixel of a mask (smallest y, then smallest x).
Eigen::Vector2i top_left(const Mask& m) {
  for (int y = m.box.y; y < m.box.y + m.box.height; ++y) {
    for (int x = m.box.x; x < m.box.x + m.box.width; ++x) {
      if (m.contains(x, y)) return {x, y};
    }
  }
  return {-1, -1};
}

Mask square(int x0, int y0, int side, int width = 64, int height = 64) {
  return lcec::mask_from_predicate(width, height, [=](int x, int y) { return x >= x0 && x < x0 + side && y >= y0 && y < y0 + side; });
}

}  // namespace

TEST_CASE("outer_contour of a square: start, orientation, length, pixel set") {
  const Mask m = square(10, 10, 20);
  const Contour c = lcec::outer_contour(m);
  CHECK(c.size() == 4u * 19u);
  CHECK(c.front() == Eigen::Vector2i(10, 10));
  CHECK(c[1] == Eigen::Vector2i(11, 10));  // clockwise on screen: along the top edge to +x
  CHECK(c.back() == Eigen::Vector2i(10, 11));
  CHECK(shoelace2(c) > 0);
  CHECK(shoelace2(c) == 2 * 19 * 19);
  check_chain(m, c);
  CHECK(as_set(c) == brute_boundary(m));
  CHECK(as_set(c).size() == c.size());  // no pixel visited twice on a convex shape
  CHECK(lcec::perimeter(c) == doctest::Approx(76.0));
}

TEST_CASE("outer_contour matches the brute-force boundary on convex and simply connected shapes") {
  struct Shape {
    const char* name;
    Mask mask;
  };
  std::vector<Shape> shapes;
  shapes.push_back({"disk", lcec::mask_from_predicate(80, 80, [](int x, int y) { return (x - 40) * (x - 40) + (y - 37) * (y - 37) <= 23 * 23; })});
  shapes.push_back({"triangle", lcec::mask_from_predicate(80, 80, [](int x, int y) {
                      // (10, 60), (70, 60), (35, 8): inside all three half-planes
                      const auto side = [&](int ax, int ay, int bx, int by) { return (bx - ax) * (y - ay) - (by - ay) * (x - ax); };
                      return side(10, 60, 35, 8) >= 0 && side(35, 8, 70, 60) >= 0 && side(70, 60, 10, 60) >= 0;
                    })});
  shapes.push_back({"diamond", lcec::mask_from_predicate(50, 50, [](int x, int y) { return std::abs(x - 25) + std::abs(y - 25) <= 12; })});
  shapes.push_back({"L", lcec::mask_from_predicate(60, 60, [](int x, int y) {
                      return (x >= 10 && x < 20 && y >= 10 && y < 50) || (x >= 10 && x < 45 && y >= 40 && y < 50);
                    })});
  shapes.push_back({"plus", lcec::mask_from_predicate(60, 60, [](int x, int y) {
                      return (x >= 25 && x < 35 && y >= 5 && y < 55) || (x >= 5 && x < 55 && y >= 25 && y < 35);
                    })});
  for (const Shape& s : shapes) {
    CAPTURE(s.name);
    const Contour c = lcec::outer_contour(s.mask);
    check_chain(s.mask, c);
    CHECK(c.front() == top_left(s.mask));
    CHECK(shoelace2(c) > 0);
    CHECK(as_set(c) == brute_boundary(s.mask));
  }
}

TEST_CASE("outer_contour ignores holes") {
  const Mask solid = square(10, 10, 30);
  const Mask holed = lcec::mask_from_predicate(64, 64, [](int x, int y) {
    const bool in_square = x >= 10 && x < 40 && y >= 10 && y < 40;
    const bool in_hole = x >= 18 && x < 30 && y >= 20 && y < 27;
    return in_square && !in_hole;
  });
  REQUIRE(holed.area < solid.area);
  const Contour c = lcec::outer_contour(holed);
  check_chain(holed, c);
  CHECK(c == lcec::outer_contour(solid));
  // A hole one pixel from the outer border: the 1-px wall is traced once, not the hole.
  const Mask thin_wall = lcec::mask_from_predicate(64, 64, [](int x, int y) {
    return x >= 10 && x < 40 && y >= 10 && y < 40 && !(x >= 11 && x < 39 && y >= 11 && y < 39);
  });
  const Contour w = lcec::outer_contour(thin_wall);
  check_chain(thin_wall, w);
  CHECK(w == lcec::outer_contour(square(10, 10, 30)));
}

TEST_CASE("outer_contour of tiny and thin masks") {
  SUBCASE("empty mask") { CHECK(lcec::outer_contour(Mask{}).empty()); }
  SUBCASE("one pixel") {
    const Mask m = square(7, 9, 1);
    const Contour c = lcec::outer_contour(m);
    REQUIRE(c.size() == 1u);
    CHECK(c[0] == Eigen::Vector2i(7, 9));
    CHECK(lcec::perimeter(c) == 0.0);
  }
  SUBCASE("two pixels") {
    const Mask m = lcec::mask_from_predicate(10, 10, [](int x, int y) { return y == 3 && (x == 4 || x == 5); });
    const Contour c = lcec::outer_contour(m);
    CHECK(c == Contour{{4, 3}, {5, 3}});
  }
  SUBCASE("horizontal 1-px line: there and back") {
    const Mask m = lcec::mask_from_predicate(20, 10, [](int x, int y) { return y == 4 && x >= 3 && x < 13; });
    const Contour c = lcec::outer_contour(m);
    REQUIRE(c.size() == 18u);
    check_chain(m, c);
    for (int i = 0; i < 10; ++i) CHECK(c[static_cast<std::size_t>(i)] == Eigen::Vector2i(3 + i, 4));
    for (int i = 10; i < 18; ++i) CHECK(c[static_cast<std::size_t>(i)] == Eigen::Vector2i(3 + 18 - i, 4));
    CHECK(lcec::perimeter(c) == doctest::Approx(18.0));
  }
  SUBCASE("vertical and diagonal 1-px lines") {
    const Mask v = lcec::mask_from_predicate(10, 20, [](int x, int y) { return x == 2 && y >= 1 && y < 16; });
    const Contour cv = lcec::outer_contour(v);
    CHECK(cv.size() == 28u);
    check_chain(v, cv);
    const Mask d = lcec::mask_from_predicate(20, 20, [](int x, int y) { return x == y && x >= 2 && x < 14; });
    const Contour cd = lcec::outer_contour(d);
    CHECK(cd.size() == 22u);
    check_chain(d, cd);
    CHECK(as_set(cd) == brute_boundary(d));
    CHECK(lcec::perimeter(cd) == doctest::Approx(22.0 * std::sqrt(2.0)));
  }
  SUBCASE("cut vertex at the start pixel is visited twice") {
    // (5,2) on top, one branch down-left, one down-right.
    const Mask m = lcec::mask_from_predicate(12, 12, [](int x, int y) { return (y == 2 && x == 5) || (y == 3 && (x == 4 || x == 6)); });
    const Contour c = lcec::outer_contour(m);
    CHECK(c == Contour{{5, 2}, {6, 3}, {5, 2}, {4, 3}});
  }
}

TEST_CASE("outer_contour traces the largest 8-connected component") {
  // A 4x4 block and a 6x6 block; and two diagonal-touching blocks that form one component.
  const Mask two = lcec::mask_from_predicate(40, 40, [](int x, int y) {
    return (x >= 2 && x < 6 && y >= 2 && y < 6) || (x >= 20 && x < 26 && y >= 10 && y < 16);
  });
  const Contour c = lcec::outer_contour(two);
  CHECK(c.front() == Eigen::Vector2i(20, 10));
  CHECK(c.size() == 20u);
  for (const auto& p : c) CHECK(p.x() >= 20);
  const Mask diagonal = lcec::mask_from_predicate(40, 40, [](int x, int y) {
    return (x >= 2 && x < 6 && y >= 2 && y < 6) || (x >= 6 && x < 9 && y >= 6 && y < 9);
  });
  const Contour cd = lcec::outer_contour(diagonal);
  check_chain(diagonal, cd);
  CHECK(as_set(cd) == brute_boundary(diagonal));
  // Equal sizes: the component met first in row-major order wins.
  const Mask tie = lcec::mask_from_predicate(40, 40, [](int x, int y) {
    return (x >= 20 && x < 24 && y >= 2 && y < 6) || (x >= 2 && x < 6 && y >= 10 && y < 14);
  });
  CHECK(lcec::outer_contour(tie).front() == Eigen::Vector2i(20, 2));
}

TEST_CASE("outer_contour of masks touching the image and box border") {
  SUBCASE("square at x = 0, y = 0 filling to the image edge") {
    const Mask m = square(0, 0, 10, 10, 10);  // the whole 10x10 image
    REQUIRE(m.box == lcec::BoxI{0, 0, 10, 10});
    const Contour c = lcec::outer_contour(m);
    CHECK(c.size() == 36u);
    CHECK(c.front() == Eigen::Vector2i(0, 0));
    check_chain(m, c);
    CHECK(as_set(c) == brute_boundary(m));
  }
  SUBCASE("shape touching the right and bottom image edges") {
    const Mask m = lcec::mask_from_predicate(30, 20, [](int x, int y) { return x + y >= 30 && y >= 5; });
    const Contour c = lcec::outer_contour(m);
    check_chain(m, c);
    CHECK(as_set(c) == brute_boundary(m));
  }
  SUBCASE("hand-made box with an offset, bits fill the box") {
    Mask m;
    m.box = lcec::BoxI{100, 50, 3, 2};
    m.bits.assign(6, 1);
    m.area = 6;
    const Contour c = lcec::outer_contour(m);
    CHECK(c == Contour{{100, 50}, {101, 50}, {102, 50}, {102, 51}, {101, 51}, {100, 51}});
  }
}

TEST_CASE("outer_contour on random blobs keeps the chain property") {
  std::uint32_t state = 12345u;
  const auto next = [&] {
    state = state * 1664525u + 1013904223u;
    return state >> 8;
  };
  for (int trial = 0; trial < 30; ++trial) {
    CAPTURE(trial);
    const int w = 8 + static_cast<int>(next() % 20), h = 8 + static_cast<int>(next() % 20);
    std::vector<std::uint8_t> bits(static_cast<std::size_t>(w * h));
    for (auto& b : bits) b = (next() % 100) < 55 ? 1 : 0;
    const Mask m = lcec::mask_from_predicate(w, h, [&](int x, int y) { return bits[static_cast<std::size_t>(y * w + x)] != 0; });
    if (m.area == 0) continue;
    const Contour c = lcec::outer_contour(m);
    check_chain(m, c);
    // The first point is the top-left pixel of the traced component: its W and N
    // neighbours would be in the same component, so they are not mask pixels.
    CHECK(!m.contains(c.front().x() - 1, c.front().y()));
    CHECK(!m.contains(c.front().x(), c.front().y() - 1));
  }
}

/// Brute-force twin of detail::largest_component_padded: a pixel flood fill (8-connected)
/// in row-major seed order, the largest component winning, earlier ones on ties.
std::vector<std::uint8_t> flood_fill_largest_padded(const Mask& mask) {
  const int w = mask.box.width, h = mask.box.height;
  std::vector<int> label(static_cast<std::size_t>(w * h), -1);
  int best = -1, next = 0;
  std::size_t best_size = 0;
  for (int seed = 0; seed < w * h; ++seed) {
    if (!mask.bits[static_cast<std::size_t>(seed)] || label[static_cast<std::size_t>(seed)] >= 0) continue;
    const int current = next++;
    std::vector<int> stack{seed};
    label[static_cast<std::size_t>(seed)] = current;
    std::size_t size = 0;
    while (!stack.empty()) {
      const int i = stack.back();
      stack.pop_back();
      ++size;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = i % w + dx, y = i / w + dy;
          if (x < 0 || y < 0 || x >= w || y >= h) continue;
          const auto j = static_cast<std::size_t>(y * w + x);
          if (mask.bits[j] && label[j] < 0) {
            label[j] = current;
            stack.push_back(y * w + x);
          }
        }
      }
    }
    if (size > best_size) {
      best_size = size;
      best = current;
    }
  }
  std::vector<std::uint8_t> grid(static_cast<std::size_t>((w + 2) * (h + 2)), 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (label[static_cast<std::size_t>(y * w + x)] == best) grid[static_cast<std::size_t>((y + 1) * (w + 2) + x + 1)] = 1;
    }
  }
  return grid;
}

TEST_CASE("the run-labelled largest component equals a pixel flood fill's") {
  // Sparse random pixels give many components and many ties; dense ones few, large, ragged.
  lcec::Random random(777);
  for (int trial = 0; trial < 200; ++trial) {
    CAPTURE(trial);
    const int w = 1 + static_cast<int>(random.below(40)), h = 1 + static_cast<int>(random.below(40));
    const std::uint32_t density = 10 + random.below(80);
    std::vector<std::uint8_t> bits(static_cast<std::size_t>(w * h));
    for (auto& b : bits) b = random.below(100) < density ? 1 : 0;
    Mask m;
    m.box = lcec::BoxI{static_cast<int>(random.below(50)), static_cast<int>(random.below(50)), w, h};
    m.bits = bits;
    for (const auto b : bits) m.area += b;
    std::vector<std::uint8_t> grid;
    int grid_width = 0;
    const bool found = lcec::detail::largest_component_padded(m, grid, grid_width);
    CHECK(found == (m.area > 0));
    CHECK(grid_width == w + 2);
    if (found) CHECK(grid == flood_fill_largest_padded(m));
  }
}

TEST_CASE("perimeter of float and double chains") {
  const std::vector<Eigen::Vector2f> tri{{0.f, 0.f}, {3.f, 0.f}, {3.f, 4.f}};
  CHECK(lcec::perimeter(tri) == doctest::Approx(12.0));
  const std::vector<Eigen::Vector2d> pair{{0.0, 0.0}, {1.0, 1.0}};
  CHECK(lcec::perimeter(pair) == doctest::Approx(2.0 * std::sqrt(2.0)));
  CHECK(lcec::perimeter(std::vector<Eigen::Vector2d>{}) == 0.0);
}
