// A tiny lcec user: projects a point through an extrinsic, with lcec::compiled runs a
// Calibrator, and with lcec::io writes a PNG. Exits non-zero when anything is off, so ctest
// sees a broken package.
#include <lcec/lcec.hpp>
#ifdef CONSUMER_WITH_IO
#include <lcec/io.hpp>
#endif

#include <cmath>
#include <iostream>

int main(int argc, char** argv) {
  const lcec::PinholeCamerad camera{700.0, 700.0, 320.0, 240.0, 640, 480};
  lcec::Isometry3d T_camera_lidar = lcec::Isometry3d::Identity();
  T_camera_lidar.linear() << 0, -1, 0, 0, 0, -1, 1, 0, 0;  // LiDAR x forward -> camera z
  const Eigen::Vector3d p_lidar(10.0, 0.0, 0.0);
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  if (!camera.project(T_camera_lidar * p_lidar, uv) || (uv - Eigen::Vector2d(320, 240)).norm() > 1e-9) {
    std::cerr << "unexpected projection " << uv.transpose() << '\n';
    return 1;
  }
#ifdef CONSUMER_WITH_COMPILED
  // solve() comes from the library (LCEC_COMPILED): with no scene it says so.
  const lcec::Calibrator<double> calibrator(camera);
  if (calibrator.solve().status != lcec::CalibrationStatus::no_scenes) return 1;
#endif
#ifdef CONSUMER_WITH_IO
  if (argc > 1) {
    lcec::Image<lcec::Rgb8> image(8, 4, 1, lcec::Rgb8{10, 200, 30});
    lcec::write_png(argv[1], image);
    if (lcec::read_image_rgb(argv[1])(7, 3) != lcec::Rgb8{10, 200, 30}) return 1;
  }
#else
  (void)argc;
  (void)argv;
#endif
  std::cout << "lcec consumer ok\n";
  return 0;
}
