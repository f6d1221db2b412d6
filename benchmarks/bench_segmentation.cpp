// Benchmark of the classical graph-based segmenter: median time and region / mask counts on
// a 1242x375 RGB frame (KITTI raw 2011_09_26 image_02 frame 0 when lcec::io and the data are
// available, else a synthetic frame) and on a 2-channel 1242x375 LiDAR-like [LIP, inverse
// depth] view. No OpenCV peer: Felzenszwalb lives in opencv_contrib's ximgproc, not core.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "lcec/core/random.hpp"
#include "lcec/segmentation/graph_segmenter.hpp"

#ifdef LCEC_BENCH_HAVE_IO
#include "lcec/io/image_io.hpp"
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
