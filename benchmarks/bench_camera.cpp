/// \file
/// bench_camera: the Kannala–Brandt fisheye model (core/fisheye.hpp) — project, project with
/// the Jacobian, unproject — on 200k rays of a 190 deg lens (the simulator's fisheye rig),
/// median of 7 runs, one thread. Accuracy: the round trip unproject(project(p)) against p.
/// With OpenCV installed, cv::fisheye::projectPoints and cv::fisheye::undistortPoints on the
/// rays up to 80 deg (OpenCV's model computes theta = atan(r), so it stops at 90 deg, and its
/// undistortPoints clamps theta_d to pi / 2), the largest difference in pixels / normalised
/// coordinates, and the time ratio.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "bench_timing.hpp"
#include "lcec/core/fisheye.hpp"
#include "lcec/core/random.hpp"
#include "lcec/sim/street.hpp"

#if defined(LCEC_HAVE_OPENCV)
#include <opencv2/calib3d.hpp>
#endif

int main() {
  using lcec::bench::median_ms;
  const int runs = 7;
  const lcec::KannalaBrandtCamerad camera = *lcec::sim::fisheye_rig().fisheye;
  const double max_theta = camera.max_incidence();
  constexpr double kPi = 3.14159265358979323846;

  // Rays uniform in azimuth and in theta up to the lens's limit, 1-50 m away.
  lcec::Random random(1);
  std::vector<Eigen::Vector3d> points(200000);
  for (Eigen::Vector3d& p : points) {
    const double theta = random.uniform(0.0, max_theta), phi = random.uniform(-kPi, kPi), range = random.uniform(1.0, 50.0);
    p = range * Eigen::Vector3d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
  }
  std::vector<Eigen::Vector2d> pixels(points.size());
  std::vector<Eigen::Vector3d> rays(points.size());
  std::vector<Eigen::Matrix<double, 2, 3>> jacobians(points.size());  // C++17's aligned new serves Eigen's alignment
  const double project_ms = median_ms(runs, [&] {
    for (std::size_t i = 0; i < points.size(); ++i) camera.project(points[i], pixels[i]);
  });
  const double jacobian_ms = median_ms(runs, [&] {
    for (std::size_t i = 0; i < points.size(); ++i) camera.project(points[i], pixels[i], jacobians[i]);
  });
  const double unproject_ms = median_ms(runs, [&] {
    for (std::size_t i = 0; i < points.size(); ++i) rays[i] = camera.unproject(pixels[i]);
  });
  double round_trip = 0;
  for (std::size_t i = 0; i < points.size(); ++i) round_trip = std::max(round_trip, (rays[i] - points[i].normalized()).norm());
  const double per_ray = 1e6 / static_cast<double>(points.size());
  std::printf("KannalaBrandtCamera, %zu rays up to %.0f deg: project %.1f ns, with Jacobian %.1f ns, unproject %.1f ns a ray; "
              "round trip max %.1e (unit rays)\n",
              points.size(), max_theta * 180.0 / kPi, project_ms * per_ray, jacobian_ms * per_ray, unproject_ms * per_ray, round_trip);

#if defined(LCEC_HAVE_OPENCV)
  std::vector<cv::Point3d> front;
  std::vector<Eigen::Vector2d> front_pixels;
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (std::atan2(points[i].head<2>().norm(), points[i].z()) < 80.0 * kPi / 180.0) {
      front.emplace_back(points[i].x(), points[i].y(), points[i].z());
      front_pixels.push_back(pixels[i]);
    }
  }
  const cv::Matx33d K(camera.fx(), 0, camera.cx(), 0, camera.fy(), camera.cy(), 0, 0, 1);
  const cv::Vec4d D(camera.coefficients().k1, camera.coefficients().k2, camera.coefficients().k3, camera.coefficients().k4);
  std::vector<cv::Point2d> cv_pixels, cv_normalised;
  const double cv_project_ms = median_ms(runs, [&] { cv::fisheye::projectPoints(front, cv_pixels, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D); });
  std::vector<cv::Point2d> measured(front_pixels.size());
  for (std::size_t i = 0; i < front_pixels.size(); ++i) measured[i] = cv::Point2d(front_pixels[i].x(), front_pixels[i].y());
  const double cv_undistort_ms = median_ms(runs, [&] { cv::fisheye::undistortPoints(measured, cv_normalised, K, D); });
  double pixel_difference = 0, normalised_difference = 0;
  for (std::size_t i = 0; i < front.size(); ++i) {
    pixel_difference = std::max(pixel_difference, std::hypot(cv_pixels[i].x - front_pixels[i].x(), cv_pixels[i].y - front_pixels[i].y()));
    const Eigen::Vector3d ray = camera.unproject(front_pixels[i]);
    const double x = ray.x() / ray.z(), y = ray.y() / ray.z();
    // x / z grows as tan(theta): compare relative to the radius.
    normalised_difference = std::max(normalised_difference, std::hypot(cv_normalised[i].x - x, cv_normalised[i].y - y) / (1 + std::hypot(x, y)));
  }
  const double front_share = static_cast<double>(front.size()) / static_cast<double>(points.size());
  std::printf("cv::fisheye on the %zu rays up to 80 deg: projectPoints %.1f ns a ray (lcec %.2fx faster), max difference %.1e px; "
              "undistortPoints %.1f ns a ray (lcec unproject %.2fx faster), max relative difference %.1e\n",
              front.size(), cv_project_ms * 1e6 / static_cast<double>(front.size()), cv_project_ms / (project_ms * front_share), pixel_difference,
              cv_undistort_ms * 1e6 / static_cast<double>(front.size()), cv_undistort_ms / (unproject_ms * front_share), normalised_difference);
#else
  std::printf("OpenCV not found: no cv::fisheye comparison\n");
#endif
  return 0;
}
