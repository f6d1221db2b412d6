/// \file
/// bench_alignment_edges: speed and accuracy of the image side of the dense edge alignment
/// (lcec/alignment/image_edges.hpp, distance_transform.hpp) on a 1242 x 375 grey image.
///
/// Data: frame 0 of kitti_raw_2011_09_26 (image_02) under LCEC_DATA_DIR (or the default
/// ../shared/data) when lcec::io and the data are present, else a synthetic street-like image
/// (fixed seed). Times: std::chrono::steady_clock, median over 30 runs after one warm-up,
/// single thread, workspaces reused (as the alignment does across frames and levels). Cases:
///   1. canny (Gaussian 5x5 sigma 1.2, 50/150, L1, 8 bins), and with the 5x5 median;
///   2. the 8 oriented Euclidean DTs of that edge map, exact and capped at 7 and 24 px (checked
///      against min(exact, cap)); one plain DT of all edges;
///   3. the pyramid: 3 levels of (canny + 8 oriented DTs) + 2 downsample2;
///   4. with OpenCV: cv::GaussianBlur + cv::Canny on the 8-bit image, cv::distanceTransform
///      (DIST_L2, DIST_MASK_PRECISE) of the same all-edges map and of the 8 bin maps, with the
///      ratio; accuracy: edge pixels shared with cv::Canny (Jaccard, and within 1 px), and the
///      max |DT difference| vs OpenCV per bin (both exact EDTs: expected ~0).
/// Like for like: both sides start from the same edge map and run on one thread
/// (cv::setNumThreads(1)); the OpenCV DT times include making its inputs from that map (the
/// inverted all-edges map; the 8 bin maps), as lcec's DTs pick their edges themselves.
/// Exit status 1 when the DTs disagree (with OpenCV, or capped with exact) or the pyramid goal is
/// missed, after printing everything.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <utility>
#include <sys/stat.h>
#include <vector>

#include "lcec/alignment/distance_transform.hpp"
#include "lcec/alignment/image_edges.hpp"
#include "lcec/core/image.hpp"
#include "lcec/core/random.hpp"

#if defined(LCEC_BENCH_HAVE_IO)
#include "lcec/io/image_io.hpp"
#include "lcec/io/kitti.hpp"
#endif

#if defined(LCEC_HAVE_OPENCV)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wcast-qual"
#pragma GCC diagnostic ignored "-Woverloaded-virtual"
#include <opencv2/core.hpp>
#include <opencv2/core/version.hpp>
#include <opencv2/imgproc.hpp>
#pragma GCC diagnostic pop
#endif

#include "bench_timing.hpp"

namespace {

using Clock = std::chrono::steady_clock;

using lcec::bench::median_ms;

// Street-like 8-bit image: sky gradient, building blocks with windows, a road with lane
// markings, poles, and pixel noise / texture patches (fixed seed).
lcec::Image<std::uint8_t> synthetic_image(int w, int h) {
  lcec::Random random(11);
  lcec::Image<float> f(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) f(x, y) = y < h / 2 ? 0.7f + 0.2f * y / h : 0.35f + 0.1f * x / w;
  for (int b = 0; b < 14; ++b) {
    const int x0 = static_cast<int>(random.uniform(0, w - 60)), bw = static_cast<int>(random.uniform(40, 160));
    const int top = static_cast<int>(random.uniform(20, h / 2)), bottom = h / 2 + static_cast<int>(random.uniform(0, 40));
    const float shade = static_cast<float>(random.uniform(0.15, 0.6));
    for (int y = top; y < std::min(bottom, h); ++y)
      for (int x = x0; x < std::min(x0 + bw, w); ++x) {
        const bool window = ((x - x0) % 18 > 6) && ((y - top) % 22 > 8);
        f(x, y) = window ? shade + 0.25f : shade;
      }
  }
  for (int x = 0; x < w; x += 97) {
    for (int y = h / 2 - 60; y < h; ++y)
      for (int k = 0; k < 4 && x + k < w; ++k) f(x + k, y) = 0.1f;
  }
  for (int y = h * 3 / 4; y < h; ++y) {
    const int c = w / 2 + (y - h * 3 / 4) * 2;
    for (int k = -3; k <= 3; ++k)
      if (c + k >= 0 && c + k < w && (y / 12) % 2 == 0) f(c + k, y) = 0.95f;
  }
  lcec::Image<std::uint8_t> out(w, h, 1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool texture = x > w * 2 / 3 && y > h / 2;  // a "hedge": strong noise
      const double noise = random.normal() * (texture ? 0.12 : 0.01);
      out(x, y) = static_cast<std::uint8_t>(std::lround(std::clamp(f(x, y) + noise, 0.0, 1.0) * 255));
    }
  return out;
}

std::string data_dir() {
  if (const char* env = std::getenv("LCEC_DATA_DIR"); env != nullptr && *env != '\0') return env;
#if defined(LCEC_DEFAULT_DATA_DIR)
  return LCEC_DEFAULT_DATA_DIR;
#else
  return "../shared/data";
#endif
}

}  // namespace

int main() {
#if defined(NDEBUG)
  std::printf("bench_alignment_edges (optimised build)\n");
#else
  std::printf("bench_alignment_edges (NOT an optimised build: times are meaningless; use -DCMAKE_BUILD_TYPE=Release)\n");
#endif
  lcec::Image<std::uint8_t> grey8;
  std::string source = "synthetic street-like image (seed 11)";
#if defined(LCEC_BENCH_HAVE_IO)
  const std::string drive = data_dir() + "/kitti_raw_2011_09_26";
  struct stat info {};
  if (::stat(drive.c_str(), &info) == 0 && S_ISDIR(info.st_mode)) {
    const lcec::FrameSequence sequence = lcec::open_kitti_raw(drive);
    grey8 = lcec::read_image_grey(sequence.image_files.at(0));
    source = "KITTI raw " + sequence.name + " frame " + sequence.frame_ids.at(0) + " (grey)";
  }
#endif
  if (grey8.empty()) grey8 = synthetic_image(1242, 375);
  const lcec::Image<float> grey = lcec::to_grey(grey8);
  const int w = grey.width(), h = grey.height();
  const int runs = 30;
  std::printf("data: %s, %dx%d, median of %d runs, single thread\n", source.c_str(), w, h, runs);

  lcec::CannyOptions options;  // the first design's defaults
  lcec::CannyWorkspace canny_ws;
  lcec::DistanceTransformWorkspace dt_ws;
  lcec::EdgeMap edges;
  std::vector<lcec::Image<float>> dts;

  const double t_canny = median_ms(runs, [&] { lcec::canny(grey, options, edges, canny_ws); });
  lcec::CannyOptions median_options = options;
  median_options.median_size = 5;
  lcec::EdgeMap edges_median;
  const double t_canny_median = median_ms(runs, [&] { lcec::canny(grey, median_options, edges_median, canny_ws); });
  lcec::canny(grey, options, edges, canny_ws);
  const double t_dt8 = median_ms(runs, [&] { lcec::oriented_distance_transforms(edges, dts, dt_ws); });
  // Capped at 7 px (the miscalibration monitor's 14 px at half resolution) and at 24 px (the
  // Calibrator's largest tau, 20 px, + 2 px of level 1): the same values below the cap.
  std::vector<lcec::Image<float>> capped;
  bool capped_ok = true;
  std::vector<std::pair<int, double>> capped_ms;
  for (const int cap : {7, 24}) {
    capped_ms.emplace_back(cap, median_ms(runs, [&] { lcec::oriented_distance_transforms(edges, capped, dt_ws, cap); }));
    for (std::size_t b = 0; b < dts.size(); ++b) {
      for (std::size_t i = 0; i < dts[b].size(); ++i) capped_ok = capped_ok && capped[b].data()[i] == std::min(dts[b].data()[i], static_cast<float>(cap));
    }
  }
  lcec::Image<float> dt_all;
  const double t_dt1 = median_ms(runs, [&] { lcec::distance_transform(edges.edges, dt_all, dt_ws); });

  // Pyramid: 3 levels, each canny + 8 oriented DTs, buffers reused per level.
  std::vector<lcec::Image<float>> levels(3);
  std::vector<lcec::EdgeMap> level_edges(3);
  std::vector<std::vector<lcec::Image<float>>> level_dts(3);
  const double t_pyramid = median_ms(runs, [&] {
    for (int l = 0; l < 3; ++l) {
      const lcec::Image<float>& image = l == 0 ? grey : levels[static_cast<std::size_t>(l)];
      if (l > 0) levels[static_cast<std::size_t>(l)] = lcec::downsample2(l == 1 ? grey : levels[1]);
      lcec::canny(l == 0 ? grey : image, options, level_edges[static_cast<std::size_t>(l)], canny_ws);
      lcec::oriented_distance_transforms(level_edges[static_cast<std::size_t>(l)], level_dts[static_cast<std::size_t>(l)], dt_ws);
    }
  });

  std::printf("%-52s %10s %s\n", "case", "median ms", "notes");
  std::printf("%-52s %10.3f %d edge pixels\n", "lcec canny (5x5 Gaussian, 50/150, L1, 8 bins)", t_canny, edges.count);
  std::printf("%-52s %10.3f %d edge pixels\n", "lcec canny + 5x5 median", t_canny_median, edges_median.count);
  std::printf("%-52s %10.3f %.3f ms per bin\n", "lcec 8 oriented DTs (exact EDT)", t_dt8, t_dt8 / 8);
  for (const auto& [cap, ms] : capped_ms) {
    std::printf("%-52s %10.3f %.2fx the exact ones; == min(exact, %d) at every pixel: %s\n",
                ("lcec 8 oriented DTs capped at " + std::to_string(cap) + " px").c_str(), ms, t_dt8 / ms, cap, capped_ok ? "yes" : "NO");
  }
  std::printf("%-52s %10.3f\n", "lcec 1 DT of all edges", t_dt1);
  std::printf("%-52s %10.3f levels %dx%d, %dx%d, %dx%d; edges %d/%d/%d\n", "lcec pyramid, 3 levels x (canny + 8 DTs) + downsample", t_pyramid,
              level_edges[0].edges.width(), level_edges[0].edges.height(), level_edges[1].edges.width(), level_edges[1].edges.height(),
              level_edges[2].edges.width(), level_edges[2].edges.height(), level_edges[0].count, level_edges[1].count, level_edges[2].count);
  std::printf("%-52s %10.1f (10 frames x pyramid; goal: the whole alignment < 1000 ms)\n", "  -> 10 KITTI frames", 10 * t_pyramid);

#if defined(LCEC_HAVE_OPENCV)
  cv::setNumThreads(1);
  const cv::Mat src(h, w, CV_8UC1, const_cast<std::uint8_t*>(grey8.data()));
  cv::Mat blurred, cv_edges;
  const double t_cv_canny = median_ms(runs, [&] {
    cv::GaussianBlur(src, blurred, cv::Size(5, 5), 1.2, 1.2);
    cv::Canny(blurred, cv_edges, 50, 150, 3, false);
  });
  // Agreement with cv::Canny.
  long both = 0, either = 0, ours_near = 0, theirs_near = 0, ours = 0, theirs = 0;
  const auto near = [&](const auto& get, int x, int y) {
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        const int xx = x + dx, yy = y + dy;
        if (xx >= 0 && yy >= 0 && xx < w && yy < h && get(xx, yy)) return true;
      }
    return false;
  };
  const auto is_ours = [&](int x, int y) { return edges.edges(x, y) != 0; };
  const auto is_theirs = [&](int x, int y) { return cv_edges.at<std::uint8_t>(y, x) != 0; };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool a = is_ours(x, y), b = is_theirs(x, y);
      both += a && b;
      either += a || b;
      ours += a;
      theirs += b;
      if (a) ours_near += near(is_theirs, x, y);
      if (b) theirs_near += near(is_ours, x, y);
    }
  // Distance transforms: OpenCV measures the distance to the nearest ZERO pixel.
  const cv::Mat edge_mat(h, w, CV_8UC1, const_cast<std::uint8_t*>(edges.edges.data()));
  const cv::Mat orientation_mat(h, w, CV_8UC1, const_cast<std::uint8_t*>(edges.orientation.data()));
  cv::Mat all_zero_at_edges, cv_dt;
  const double t_cv_dt1 = median_ms(runs, [&] {
    cv::compare(edge_mat, 0, all_zero_at_edges, cv::CMP_EQ);
    cv::distanceTransform(all_zero_at_edges, cv_dt, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  });
  // Bin b takes the edges of bins b - 1, b and b + 1 (mod 8), as oriented_distance_transforms.
  std::vector<cv::Mat> bin_inputs(8), bin_dts(8);
  for (cv::Mat& input : bin_inputs) input.create(h, w, CV_8UC1);
  const double t_cv_dt8 = median_ms(runs, [&] {
    for (cv::Mat& input : bin_inputs) input.setTo(255);
    for (int y = 0; y < h; ++y) {
      const std::uint8_t* e = edge_mat.ptr<std::uint8_t>(y);
      const std::uint8_t* o = orientation_mat.ptr<std::uint8_t>(y);
      for (int x = 0; x < w; ++x) {
        if (e[x] == 0) continue;
        for (const int d : {7, 0, 1}) bin_inputs[static_cast<std::size_t>((o[x] + d) % 8)].ptr<std::uint8_t>(y)[x] = 0;
      }
    }
    for (int b = 0; b < 8; ++b)
      cv::distanceTransform(bin_inputs[static_cast<std::size_t>(b)], bin_dts[static_cast<std::size_t>(b)], cv::DIST_L2, cv::DIST_MASK_PRECISE);
  });
  lcec::oriented_distance_transforms(edges, dts, dt_ws);
  lcec::distance_transform(edges.edges, dt_all, dt_ws);
  double max_diff_all = 0, max_diff_bins = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      max_diff_all = std::max(max_diff_all, static_cast<double>(std::abs(dt_all(x, y) - cv_dt.at<float>(y, x))));
      for (int b = 0; b < 8; ++b) {
        max_diff_bins = std::max(max_diff_bins, static_cast<double>(std::abs(dts[static_cast<std::size_t>(b)](x, y) -
                                                                              bin_dts[static_cast<std::size_t>(b)].at<float>(y, x))));
      }
    }
  std::printf("%-52s %10.3f ratio OpenCV/lcec %.2fx; %ld edge pixels\n", "OpenCV " CV_VERSION " GaussianBlur + Canny (8-bit)", t_cv_canny,
              t_cv_canny / t_canny, theirs);
  std::printf("%-52s %10.3f ratio OpenCV/lcec %.2fx; max |diff| %.3g px\n", "OpenCV distanceTransform L2 PRECISE, all edges", t_cv_dt1,
              t_cv_dt1 / t_dt1, max_diff_all);
  std::printf("%-52s %10.3f ratio OpenCV/lcec %.2fx; max |diff| %.3g px\n", "OpenCV distanceTransform L2 PRECISE, 8 bin maps", t_cv_dt8,
              t_cv_dt8 / t_dt8, max_diff_bins);
  std::printf("edge agreement with cv::Canny: %.1f%% identical pixels (Jaccard); %.1f%% of lcec's within 1 px of OpenCV's, %.1f%% of OpenCV's within 1 px of lcec's\n",
              100.0 * both / std::max(either, 1L), 100.0 * ours_near / std::max(ours, 1L), 100.0 * theirs_near / std::max(theirs, 1L));
  std::printf("  (OpenCV rounds the blurred image to 8 bits; lcec keeps it in float: differences are threshold ties)\n");
  std::printf("like for like: the same image and edge map, 1 thread each; OpenCV's DT times include making its input maps;\n"
              "  canny: OpenCV on the 8-bit image, lcec on its float copy (converted untimed), also giving orientation bins\n");
  const bool dt_ok = max_diff_all < 1e-3 && max_diff_bins < 1e-3;
  std::printf("DT agreement with OpenCV (both exact): %s\n", dt_ok ? "OK" : "MISMATCH");
#else
  std::printf("OpenCV (core + imgproc) not found: peer comparison skipped\n");
  const bool dt_ok = true;
#endif
  const bool goal_met = t_pyramid <= 30;
  std::printf("goal: pyramid (3 levels, canny + 8 DTs) <= 30 ms per 1242x375 frame: %s (%.2f ms)\n", goal_met ? "MET" : "NOT MET", t_pyramid);
  if (!goal_met) std::printf("missed goal: pyramid <= 30 ms per frame\n");
  return dt_ok && capped_ok && goal_met ? 0 : 1;
}
