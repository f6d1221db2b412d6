#pragma once
/// \file
/// The injected behaviours and their compile-time checks.
///
///  - Segmenter: `std::vector<Mask> operator()(const Image<float>& image, ImageKind kind)`;
///    the image has 1–3 channels in [0, 1]. A LiDAR view arrives as [LIP, inverse depth]
///    (2 channels) when `segmenter_channels(segmenter, kind)` says 2 (see below).
///  - DepthEstimator: `Image<float> operator()(const Image<Rgb8>& rgb)`: relative depth, any
///    monotone scale (normalised inside lcec).
///
/// Both are called through a const reference. Where a stage runs them in parallel (the
/// Calibrator, dual_path_matching; their docs say which), calls come from several threads at
/// once, so they must be safe to call concurrently; with num_threads = 1 every call comes
/// from the calling thread.

#include <type_traits>
#include <utility>
#include <vector>

#include "lcec/core/image.hpp"
#include "lcec/segmentation/mask.hpp"

namespace lcec {

/// What an image handed to a segmenter shows, so one callable can treat each modality its
/// own way.
enum class ImageKind {
  camera_rgb,     ///< camera frame, 3 channels
  camera_depth,   ///< estimated camera depth, 1 channel
  lidar_intensity,///< LiDAR intensity projection (LIP), 1 or 2 channels
  lidar_depth,    ///< LiDAR depth projection (LDP), 1 or 2 channels
};

/// Segmenter check: invocable as `std::vector<Mask>(const Image<float>&, ImageKind)`.
template <class S>
inline constexpr bool is_segmenter_v = std::is_invocable_r_v<std::vector<Mask>, const S&, const Image<float>&, ImageKind>;

/// DepthEstimator check: invocable as `Image<float>(const Image<Rgb8>&)`.
template <class D>
inline constexpr bool is_depth_estimator_v = std::is_invocable_r_v<Image<float>, const D&, const Image<Rgb8>&>;

/// The "no depth estimator" default: turns the spatial pathway off (reports say so).
struct NoDepthEstimator {};

template <class S>
constexpr void check_segmenter() {
  static_assert(is_segmenter_v<S>,
                "lcec: a Segmenter must be callable as `std::vector<lcec::Mask> operator()(const lcec::Image<float>& image, "
                "lcec::ImageKind kind) const` (image: 1-3 channels in [0, 1]).");
}

namespace detail {

template <class S, class = void>
struct has_channels_member : std::false_type {};

template <class S>
struct has_channels_member<S, std::void_t<decltype(static_cast<int>(std::declval<const S&>().channels(std::declval<ImageKind>())))>>
    : std::true_type {};

}  // namespace detail

/// True when `s.channels(kind)` is a valid call on a const S returning something convertible to int.
template <class S>
inline constexpr bool has_channels_v = detail::has_channels_member<S>::value;

/// How many channels segmenter `s` wants for images of `kind`: `s.channels(kind)` when S has
/// such a member, else 1 for LiDAR views and camera depth, 3 for camera RGB.
template <class S>
int segmenter_channels(const S& s, ImageKind kind) {
  if constexpr (has_channels_v<S>) {
    return static_cast<int>(s.channels(kind));
  } else {
    (void)s;
    return kind == ImageKind::camera_rgb ? 3 : 1;
  }
}

template <class D>
constexpr void check_depth_estimator() {
  static_assert(std::is_same_v<D, NoDepthEstimator> || is_depth_estimator_v<D>,
                "lcec: a DepthEstimator must be callable as `lcec::Image<float> operator()(const lcec::Image<lcec::Rgb8>& rgb) "
                "const` (relative depth, any monotone scale), or be lcec::NoDepthEstimator.");
}

/// A non-owning, type-erased Segmenter: the pipeline's stages are instantiated once with it
/// instead of once per segmenter type (each copy of them costs a minute of compile time).
/// The segmenter must outlive the reference.
class SegmenterRef {
 public:
  template <class S, class = std::enable_if_t<!std::is_same_v<S, SegmenterRef>>>
  explicit SegmenterRef(const S& segmenter)
      : object_(&segmenter),
        segment_([](const void* object, const Image<float>& image, ImageKind kind) -> std::vector<Mask> {
          return (*static_cast<const S*>(object))(image, kind);
        }),
        channels_([](const void* object, ImageKind kind) { return segmenter_channels(*static_cast<const S*>(object), kind); }) {
    check_segmenter<S>();
  }
  std::vector<Mask> operator()(const Image<float>& image, ImageKind kind) const { return segment_(object_, image, kind); }
  int channels(ImageKind kind) const { return channels_(object_, kind); }

 private:
  const void* object_;
  std::vector<Mask> (*segment_)(const void*, const Image<float>&, ImageKind);
  int (*channels_)(const void*, ImageKind);
};

/// A non-owning, type-erased DepthEstimator; empty (no depth, the spatial pathway off) when
/// made from NoDepthEstimator. The estimator must outlive the reference.
class DepthEstimatorRef {
 public:
  template <class D, class = std::enable_if_t<!std::is_same_v<D, DepthEstimatorRef>>>
  explicit DepthEstimatorRef(const D& depth_estimator) {
    check_depth_estimator<D>();
    if constexpr (!std::is_same_v<D, NoDepthEstimator>) {
      object_ = &depth_estimator;
      estimate_ = [](const void* object, const Image<Rgb8>& rgb) -> Image<float> { return (*static_cast<const D*>(object))(rgb); };
    }
  }
  explicit operator bool() const noexcept { return estimate_ != nullptr; }
  /// Precondition: not empty.
  Image<float> operator()(const Image<Rgb8>& rgb) const { return estimate_(object_, rgb); }

 private:
  const void* object_ = nullptr;
  Image<float> (*estimate_)(const void*, const Image<Rgb8>&) = nullptr;
};

/// Whether `depth_estimator` gives depth: false for NoDepthEstimator and an empty DepthEstimatorRef.
template <class D>
bool gives_depth(const D& depth_estimator) noexcept {
  if constexpr (std::is_same_v<D, NoDepthEstimator>) {
    (void)depth_estimator;
    return false;
  } else if constexpr (std::is_same_v<D, DepthEstimatorRef>) {
    return static_cast<bool>(depth_estimator);
  } else {
    (void)depth_estimator;
    return true;
  }
}

}  // namespace lcec
