// Benchmark of the classical graph-based segmenter: median time and region / mask counts on
// a 1242x375 RGB frame (KITTI raw 2011_09_26 image_02 frame 0 when lcec::io and the data are
// available, else a synthetic frame) and on a 2-channel 1242x375 LiDAR-like [LIP, inverse
// depth] view. No OpenCV peer: Felzenszwalb lives in opencv_contrib's ximgproc, not core.
//
// With the data, the LiDAR views of KITTI raw and KITTI-360 (10 frames each, rendered at the
// truth) are segmented at full size and at 1/2 and 1/3 (GraphSegmenterOptions::
// lidar_downsample), and each reduced segmentation is scored against the full-size one:
// the area-weighted mean of every full-size mask's best IoU, and the share of full-size masks
// with a match of IoU >= 0.7. The same scores between two full-size views 0.2 deg apart
// (the jitter of a DPCM round) say what mask agreement the pipeline lives with anyway.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "lcec/core/random.hpp"
#include "lcec/segmentation/graph_segmenter.hpp"

#ifdef LCEC_BENCH_HAVE_IO
#include "lcec/core/metrics.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/discriminator/scene_discriminator.hpp"
#include "lcec/io/image_io.hpp"
#include "lcec/io/kitti.hpp"
#include "lcec/io/lidar_bin.hpp"
#include "lcec/projection/densify.hpp"
#include "lcec/projection/virtual_camera.hpp"
#endif

namespace {

using Clock = std::chrono::steady_clock;

/// A synthetic road-scene-like RGB frame: sky, road, a few boxes, texture noise.
lcec::Image<float> synthetic_rgb(int w, int h) {
  lcec::Random rng(1);
  lcec::Image<float> image(w, h, 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      float r = 0.55f, g = 0.7f, b = 0.9f;                      // sky
      if (y > h / 2) r = g = b = 0.35f + 0.1f * (y - h / 2) / static_cast<float>(h);  // road
      if (((x / 150) % 3 == 1) && y > h / 3 && y < 3 * h / 4) {  // boxes
        r = 0.2f + 0.1f * static_cast<float>((x / 150) % 5);
        g = 0.3f;
        b = 0.25f;
      }
      image(x, y, 0) = r + static_cast<float>(0.03 * rng.normal());
      image(x, y, 1) = g + static_cast<float>(0.03 * rng.normal());
      image(x, y, 2) = b + static_cast<float>(0.03 * rng.normal());
    }
  }
  return image;
}

/// A LiDAR-like [LIP, inverse depth] view: ground with inverse depth falling towards the
/// horizon, box obstacles at fixed depths, no data (0) above the horizon; as after the
/// densification of ARCHITECTURE.md "Measured choices" (beam gaps already filled).
lcec::Image<float> synthetic_lidar(int w, int h) {
  lcec::Random rng(2);
  lcec::Image<float> image(w, h, 2, 0.0f);
  for (int y = h / 3; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      float intensity = 0.3f, inv_depth = 0.05f + 0.6f * (y - h / 3) / static_cast<float>(h);
      const int obstacle = x / 200;
      if (obstacle % 2 == 1 && y < 2 * h / 3) {
        intensity = 0.1f + 0.15f * static_cast<float>(obstacle);
        inv_depth = 0.2f + 0.1f * static_cast<float>(obstacle);
      }
      image(x, y, 0) = std::clamp(intensity + static_cast<float>(0.05 * rng.normal()), 0.0f, 1.0f);
      image(x, y, 1) = std::clamp(inv_depth + static_cast<float>(0.01 * rng.normal()), 0.0f, 1.0f);
    }
  }
  return image;
}

void run(const char* name, const lcec::Image<float>& image, lcec::ImageKind kind, int repeats) {
  const lcec::GraphSegmenter segmenter;
  const lcec::FelzenszwalbOptions options = segmenter.options.felzenszwalb(kind);
  std::vector<double> label_ms, segment_ms;
  int regions = 0;
  std::size_t masks = 0;
  for (int i = 0; i < repeats; ++i) {
    auto t0 = Clock::now();
    const lcec::Image<std::int32_t> labels = lcec::felzenszwalb_labels(image, options);
    auto t1 = Clock::now();
    const std::vector<lcec::Mask> kept = segmenter(image, kind);
    auto t2 = Clock::now();
    label_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    segment_ms.push_back(std::chrono::duration<double, std::milli>(t2 - t1).count());
    regions = 1 + *std::max_element(labels.data(), labels.data() + labels.size());
    masks = kept.size();
  }
  std::sort(label_ms.begin(), label_ms.end());
  std::sort(segment_ms.begin(), segment_ms.end());
  std::printf("%-34s %dx%dx%d  k=%.0f  labels: median %7.2f ms  regions %4d | GraphSegmenter: median %7.2f ms  masks kept %3zu\n", name,
              image.width(), image.height(), image.channels(), options.scale, label_ms[label_ms.size() / 2], regions,
              segment_ms[segment_ms.size() / 2], masks);
}

#ifdef LCEC_BENCH_HAVE_IO
/// How well the masks of `test` reproduce those of `reference` (same image size).
struct MaskAgreement {
  double weighted_iou = 0;    ///< area-weighted mean over reference masks of the best IoU
  double matched_share = 0;   ///< share of reference masks whose best IoU is >= 0.7
};

MaskAgreement agreement(const std::vector<lcec::Mask>& reference, const std::vector<lcec::Mask>& test, int width, int height) {
  const lcec::Image<std::int32_t> a = lcec::labels_from_masks(reference, width, height);
  const lcec::Image<std::int32_t> b = lcec::labels_from_masks(test, width, height);
  std::map<std::pair<std::int32_t, std::int32_t>, long> overlap;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a.data()[i] >= 0 && b.data()[i] >= 0) ++overlap[{a.data()[i], b.data()[i]}];
  }
  std::vector<double> best(reference.size(), 0.0);
  for (const auto& [pair, inter] : overlap) {
    const double area_a = reference[static_cast<std::size_t>(pair.first)].area, area_b = test[static_cast<std::size_t>(pair.second)].area;
    const double iou = static_cast<double>(inter) / (area_a + area_b - static_cast<double>(inter));
    best[static_cast<std::size_t>(pair.first)] = std::max(best[static_cast<std::size_t>(pair.first)], iou);
  }
  MaskAgreement out;
  double total_area = 0;
  for (std::size_t m = 0; m < reference.size(); ++m) {
    out.weighted_iou += best[m] * reference[m].area;
    total_area += reference[m].area;
    if (best[m] >= 0.7) out.matched_share += 1.0;
  }
  if (total_area > 0) out.weighted_iou /= total_area;
  if (!reference.empty()) out.matched_share /= static_cast<double>(reference.size());
  return out;
}

/// The segmenter's input for the LiDAR view of `cloud` at `pose`, as the DPCM rounds make it.
lcec::Image<float> lidar_view_input(const std::vector<lcec::PointXYZI>& cloud, const lcec::PinholeCamerad& camera, const lcec::Isometry3d& pose) {
  const auto view = lcec::render(cloud, camera, pose);
  return lcec::detail::lidar_segmenter_input(lcec::densify_intensity(view), lcec::densify_depth(view), lcec::ImageKind::lidar_intensity, 2);
}

/// Full size against lidar_downsample 2 and 3, and against a full-size view 0.2 deg away.
void compare_downsampling(const std::string& name, const lcec::FrameSequence& sequence) {
  constexpr int kFactors[] = {1, 2, 3};
  struct Totals {
    double ms = 0, masks = 0, iou = 0, matched = 0;
  };
  Totals totals[3], jitter;
  const std::size_t frames = std::min<std::size_t>(10, sequence.size());
  const lcec::PinholeCamerad& camera = sequence.calibration.camera;
  const lcec::Isometry3d truth = sequence.calibration.T_camera_lidar;
  lcec::Random random(1);
  const lcec::Isometry3d jittered = lcec::perturbed_pose(truth, 0.2, 0.0, random);
  for (std::size_t f = 0; f < frames; ++f) {
    const auto cloud = lcec::read_velodyne_bin(sequence.lidar_files[f]);
    const lcec::Image<float> input = lidar_view_input(cloud, camera, truth);
    std::vector<lcec::Mask> full;
    for (int i = 0; i < 3; ++i) {
      lcec::GraphSegmenter segmenter;
      segmenter.options.lidar_downsample = kFactors[i];
      std::vector<double> ms;
      std::vector<lcec::Mask> masks;
      for (int repeat = 0; repeat < 3; ++repeat) {
        const auto t0 = Clock::now();
        masks = segmenter(input, lcec::ImageKind::lidar_intensity);
        ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
      }
      std::sort(ms.begin(), ms.end());
      if (i == 0) full = masks;
      const MaskAgreement score = agreement(full, masks, input.width(), input.height());
      totals[i].ms += ms[1];
      totals[i].masks += static_cast<double>(masks.size());
      totals[i].iou += score.weighted_iou;
      totals[i].matched += score.matched_share;
    }
    const MaskAgreement score =
        agreement(full, lcec::GraphSegmenter{}(lidar_view_input(cloud, camera, jittered), lcec::ImageKind::lidar_intensity), input.width(), input.height());
    jitter.iou += score.weighted_iou;
    jitter.matched += score.matched_share;
  }
  const double n = static_cast<double>(frames);
  for (int i = 0; i < 3; ++i) {
    std::printf("%-12s LiDAR view at 1/%d: median %6.2f ms  masks %5.1f  area-weighted best IoU %.3f  masks matched (IoU >= 0.7) %4.1f %%\n",
                name.c_str(), kFactors[i], totals[i].ms / n, totals[i].masks / n, totals[i].iou / n, 100.0 * totals[i].matched / n);
  }
  std::printf("%-12s full size, view 0.2 deg away:                   area-weighted best IoU %.3f  masks matched (IoU >= 0.7) %4.1f %%\n",
              name.c_str(), jitter.iou / n, 100.0 * jitter.matched / n);
}
#endif

}  // namespace

int main() {
  try {
    const int w = 1242, h = 375, repeats = 11;
    lcec::Image<float> rgb;
    std::string rgb_name = "synthetic RGB";
#ifdef LCEC_BENCH_HAVE_IO
    const std::string path = std::string(LCEC_DEFAULT_DATA_DIR) + "/kitti_raw_2011_09_26/image_02/data/0000000000.png";
    try {
      rgb = lcec::to_float(lcec::read_image_rgb(path));
      rgb_name = "KITTI 2011_09_26 frame 0 (RGB)";
    } catch (const lcec::Error& e) {
      std::printf("could not read %s (%s): using a synthetic frame\n", path.c_str(), e.what());
    }
#endif
    if (rgb.empty()) rgb = synthetic_rgb(w, h);
    run(rgb_name.c_str(), rgb, lcec::ImageKind::camera_rgb, repeats);
    run("synthetic LiDAR [LIP, inv depth]", synthetic_lidar(w, h), lcec::ImageKind::lidar_depth, repeats);
#ifdef LCEC_BENCH_HAVE_IO
    const char* env = std::getenv("LCEC_DATA_DIR");
    const std::string data = (env != nullptr && *env != '\0') ? env : LCEC_DEFAULT_DATA_DIR;
    try {
      std::printf("LiDAR views at the truth, mean over 10 frames (1/1 is today's reference):\n");
      compare_downsampling("KITTI raw", lcec::open_kitti_raw(data + "/kitti_raw_2011_09_26"));
      compare_downsampling("KITTI-360", lcec::open_kitti360(data + "/kitti360_2013_05_28"));
    } catch (const lcec::Error& e) {
      std::printf("no mask comparison on real LiDAR views (%s)\n", e.what());
    }
#endif
#ifdef LCEC_HAVE_OPENCV
    std::printf("peer: none (Felzenszwalb is in opencv_contrib ximgproc, not in core OpenCV)\n");
#else
    std::printf("peer: none (built without OpenCV; core OpenCV has no Felzenszwalb segmenter anyway)\n");
#endif
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_segmentation: %s\n", e.what());
    return 1;
  }
  return 0;
}
