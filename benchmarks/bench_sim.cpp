/// \file
/// bench_sim: the procedural street simulator (lcec/sim/street.hpp) — time to build the
/// world of a 10-scene street, one camera image (1242x375, supersample 1 and 2), one LiDAR
/// scan per beam model (128 / 64 / 32 / 16 beams) with its points, and scan + image per model. Scene 0 of the default
/// sequence (seed 0), single thread, median of 5 runs after one warm-up. The budget:
/// a 64-beam scan plus its image in < 1 s on one core. Then the fisheye rig (1280x960, 190
/// deg): its image, the Calibrator's pinhole view of it (make_pinhole_view, once per
/// Calibrator; resample, once per scene), and how far the resampled view is from the same
/// view rendered directly as a pinhole (mean absolute difference, 8-bit grey levels).

#include <cmath>
#include <cstdio>
#include <vector>

#include "bench_timing.hpp"
#include "lcec/projection/pinhole_view.hpp"
#include "lcec/sim/street.hpp"

int main() {
  using lcec::bench::median_ms;
  const int runs = 5;
  lcec::sim::StreetOptions options;
  const double length = lcec::sim::street_length(options);
  lcec::sim::StreetWorld world;
  const double world_ms = median_ms(runs, [&] { world = lcec::sim::make_street_world(length, options.seed); });
  std::printf("make_street_world (%.0f m, %zu primitives): %.2f ms\n", length + lcec::sim::kStreetMarginM, world.primitives.size(), world_ms);

  const lcec::Isometry3d T_world_lidar = lcec::sim::street_trajectory(options).front();
  lcec::sim::SimScene scene;
  double image_ms[2] = {0, 0};
  for (const int n : {1, 2}) {
    options.supersample = n;
    image_ms[n - 1] = median_ms(runs, [&] { lcec::sim::render_camera(world, T_world_lidar, options, 1, scene); });
    std::printf("camera image %dx%d, supersample %d: %.1f ms\n", options.camera.width(), options.camera.height(), n, image_ms[n - 1]);
  }
  std::printf("%-6s %10s %10s %22s %22s\n", "beams", "scan ms", "points", "scan + image(ss 1) ms", "scan + image(ss 2) ms");
  for (const int beams : {128, 64, 32, 16}) {
    options.lidar = lcec::sim::LidarModel::with_beams(beams);
    const double scan_ms = median_ms(runs, [&] { lcec::sim::scan_lidar(world, T_world_lidar, options.lidar, 1, scene); });
    std::printf("%-6d %10.1f %10zu %22.1f %22.1f\n", beams, scan_ms, scene.cloud.size(), scan_ms + image_ms[0], scan_ms + image_ms[1]);
  }

  lcec::sim::StreetOptions fisheye_options;
  lcec::sim::fisheye_rig().apply(fisheye_options);
  fisheye_options.image_noise = 0;  // the comparison below is of geometry, not of two noise draws
  const lcec::KannalaBrandtCamerad& fisheye = *fisheye_options.fisheye;
  const double fisheye_ms = median_ms(runs, [&] { lcec::sim::render_camera(world, T_world_lidar, fisheye_options, 1, scene); });
  lcec::PinholeView<double> view;
  const double view_ms = median_ms(runs, [&] { view = lcec::make_pinhole_view(fisheye); });
  lcec::Image<lcec::Rgb8> resampled;
  const double resample_ms = median_ms(runs, [&] { resampled = lcec::resample(scene.image, view); });
  lcec::sim::StreetOptions direct_options = fisheye_options;
  direct_options.fisheye.reset();
  direct_options.camera = view.camera;
  lcec::sim::SimScene direct;
  lcec::sim::render_camera(world, T_world_lidar, direct_options, 1, direct);
  double difference = 0;
  for (int v = 0; v < resampled.height(); ++v) {
    for (int u = 0; u < resampled.width(); ++u) difference += std::abs(lcec::luma(resampled(u, v)) - lcec::luma(direct.image(u, v)));
  }
  difference /= static_cast<double>(resampled.width()) * resampled.height();
  std::printf("fisheye image %dx%d, supersample %d: %.1f ms; pinhole view %dx%d: make_pinhole_view %.1f ms, resample %.2f ms; "
              "view vs the pinhole rendered directly: %.2f grey levels mean absolute difference\n",
              fisheye.width(), fisheye.height(), fisheye_options.supersample, fisheye_ms, view.camera.width(), view.camera.height(), view_ms,
              resample_ms, difference);
  return 0;
}
