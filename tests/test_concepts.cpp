// Compile-time checks of the injected-behaviour concepts (Segmenter, DepthEstimator) and
// segmenter_channels with and without a `channels` member.

#include <doctest/doctest.h>

#include <vector>

#include "lcec/segmentation/concepts.hpp"
#include "lcec/segmentation/graph_segmenter.hpp"

// Callables as named (not anonymous-namespace) variables: several are only used inside
// decltype, which clang would flag as unneeded internal declarations.
namespace concepts_test {

using lcec::Image;
using lcec::ImageKind;
using lcec::Mask;
using lcec::Rgb8;

inline const auto good_segmenter = [](const Image<float>&, ImageKind) { return std::vector<Mask>{}; };
inline const auto wrong_return_segmenter = [](const Image<float>&, ImageKind) { return 1; };
inline const auto wrong_arg_segmenter = [](const Image<Rgb8>&, ImageKind) { return std::vector<Mask>{}; };
inline const auto missing_kind_segmenter = [](const Image<float>&) { return std::vector<Mask>{}; };

inline const auto good_depth = [](const Image<Rgb8>& rgb) { return Image<float>(rgb.width(), rgb.height()); };
inline const auto wrong_return_depth = [](const Image<Rgb8>&) { return std::vector<float>{}; };
inline const auto wrong_arg_depth = [](const Image<float>& f) { return f; };

}  // namespace concepts_test

namespace {

using namespace concepts_test;

/// Segmenter with no channels member: segmenter_channels falls back to the defaults.
struct PlainSegmenter {
  std::vector<Mask> operator()(const Image<float>&, ImageKind) const { return {}; }
};

/// Segmenter that asks for 3 channels everywhere.
struct WideSegmenter {
  std::vector<Mask> operator()(const Image<float>&, ImageKind) const { return {}; }
  int channels(ImageKind) const { return 3; }
};

/// A `channels` member with the wrong signature is not used.
struct OddSegmenter {
  std::vector<Mask> operator()(const Image<float>&, ImageKind) const { return {}; }
  int channels() const { return 7; }
};

static_assert(lcec::is_segmenter_v<decltype(good_segmenter)>);
static_assert(!lcec::is_segmenter_v<decltype(wrong_return_segmenter)>);
static_assert(!lcec::is_segmenter_v<decltype(wrong_arg_segmenter)>);
static_assert(!lcec::is_segmenter_v<decltype(missing_kind_segmenter)>);
static_assert(!lcec::is_segmenter_v<int>);
static_assert(lcec::is_segmenter_v<PlainSegmenter>);
static_assert(lcec::is_segmenter_v<lcec::GraphSegmenter>);

static_assert(lcec::is_depth_estimator_v<decltype(good_depth)>);
static_assert(!lcec::is_depth_estimator_v<decltype(wrong_return_depth)>);
static_assert(!lcec::is_depth_estimator_v<decltype(wrong_arg_depth)>);
static_assert(!lcec::is_depth_estimator_v<lcec::NoDepthEstimator>);
static_assert(!lcec::is_depth_estimator_v<lcec::GraphSegmenter>);

static_assert(lcec::has_channels_v<lcec::GraphSegmenter>);
static_assert(lcec::has_channels_v<WideSegmenter>);
static_assert(!lcec::has_channels_v<PlainSegmenter>);
static_assert(!lcec::has_channels_v<OddSegmenter>);

// The boundary checks compile for valid types (invalid ones would fail the static_assert).
constexpr bool boundary_checks_compile() {
  lcec::check_segmenter<lcec::GraphSegmenter>();
  lcec::check_segmenter<decltype(good_segmenter)>();
  lcec::check_depth_estimator<lcec::NoDepthEstimator>();
  lcec::check_depth_estimator<decltype(good_depth)>();
  return true;
}
static_assert(boundary_checks_compile());

}  // namespace

TEST_CASE("segmenter_channels uses the channels member when there is one") {
  const lcec::GraphSegmenter graph;
  CHECK(lcec::segmenter_channels(graph, ImageKind::lidar_intensity) == 2);
  CHECK(lcec::segmenter_channels(graph, ImageKind::lidar_depth) == 2);
  CHECK(lcec::segmenter_channels(graph, ImageKind::camera_rgb) == 3);
  CHECK(lcec::segmenter_channels(graph, ImageKind::camera_depth) == 1);
  CHECK(lcec::segmenter_channels(WideSegmenter{}, ImageKind::lidar_depth) == 3);
}

TEST_CASE("segmenter_channels defaults: 1 for LiDAR views and camera depth, 3 for camera RGB") {
  for (const auto& segmenter : {PlainSegmenter{}}) {
    CHECK(lcec::segmenter_channels(segmenter, ImageKind::lidar_intensity) == 1);
    CHECK(lcec::segmenter_channels(segmenter, ImageKind::lidar_depth) == 1);
    CHECK(lcec::segmenter_channels(segmenter, ImageKind::camera_rgb) == 3);
    CHECK(lcec::segmenter_channels(segmenter, ImageKind::camera_depth) == 1);
  }
  CHECK(lcec::segmenter_channels(good_segmenter, ImageKind::camera_rgb) == 3);
  CHECK(lcec::segmenter_channels(OddSegmenter{}, ImageKind::lidar_depth) == 1);
  CHECK(good_segmenter(Image<float>(1, 1), ImageKind::camera_rgb).empty());
  CHECK(good_depth(Image<Rgb8>(2, 3)).width() == 2);
}

TEST_CASE("SegmenterRef forwards the calls, the image and the kind, and the channels of the segmenter it refers to") {
  struct Recording {
    mutable int calls = 0;
    mutable ImageKind last_kind = ImageKind::camera_rgb;
    std::vector<Mask> operator()(const Image<float>& image, ImageKind kind) const {
      ++calls;
      last_kind = kind;
      return std::vector<Mask>(static_cast<std::size_t>(image.width()));  // as many masks as columns
    }
    int channels(ImageKind kind) const { return kind == ImageKind::lidar_depth ? 2 : 1; }
  };
  const Recording recording;
  const lcec::SegmenterRef ref(recording);
  static_assert(lcec::is_segmenter_v<lcec::SegmenterRef> && lcec::has_channels_v<lcec::SegmenterRef>);
  CHECK(ref(Image<float>(5, 2), ImageKind::lidar_depth).size() == 5);
  CHECK(recording.calls == 1);
  CHECK(recording.last_kind == ImageKind::lidar_depth);
  CHECK(lcec::segmenter_channels(ref, ImageKind::lidar_depth) == 2);
  CHECK(lcec::segmenter_channels(ref, ImageKind::camera_rgb) == 1);
  // Without a channels member, the defaults of the referred type.
  const PlainSegmenter plain;
  CHECK(lcec::segmenter_channels(lcec::SegmenterRef(plain), ImageKind::camera_rgb) == 3);
  CHECK(lcec::segmenter_channels(lcec::SegmenterRef(plain), ImageKind::lidar_intensity) == 1);
}

TEST_CASE("DepthEstimatorRef is empty for NoDepthEstimator and forwards to a real estimator") {
  const lcec::NoDepthEstimator none;
  const lcec::DepthEstimatorRef empty(none);
  CHECK_FALSE(static_cast<bool>(empty));
  CHECK_FALSE(lcec::gives_depth(empty));
  CHECK_FALSE(lcec::gives_depth(none));
  const lcec::DepthEstimatorRef ref(good_depth);
  REQUIRE(static_cast<bool>(ref));
  CHECK(lcec::gives_depth(ref));
  CHECK(lcec::gives_depth(good_depth));
  const Image<float> depth = ref(Image<Rgb8>(4, 3));
  CHECK(depth.width() == 4);
  CHECK(depth.height() == 3);
  static_assert(lcec::is_depth_estimator_v<lcec::DepthEstimatorRef>);
}
