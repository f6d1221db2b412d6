// Compile-cost probe (scripts/compile-cost.sh): a consumer's translation unit that runs the
// whole calibration with the default segmenter, for LCEC_PROBE_SCALAR (double or float).
// With -DLCEC_COMPILED (what linking lcec::compiled gives) solve() is not instantiated here.
#include <lcec/pipeline/calibrator.hpp>

#include <iostream>
#include <vector>

#ifndef LCEC_PROBE_SCALAR
#define LCEC_PROBE_SCALAR double
#endif

int main() {
  using Scalar = LCEC_PROBE_SCALAR;
  const lcec::PinholeCamera<Scalar> camera{Scalar(700), Scalar(700), Scalar(320), Scalar(240), 640, 480};
  lcec::Calibrator<Scalar> calibrator(camera);
  const std::vector<lcec::PointXYZI> cloud(100, lcec::PointXYZI{10.0f, 0.0f, 0.0f, 0.5f});
  calibrator.add_scene(cloud, lcec::Image<lcec::Rgb8>(640, 480, 1, lcec::Rgb8{}));
  const lcec::CalibrationResult<Scalar> result = calibrator.solve();
  std::cout << lcec::to_string(result.status) << '\n';
  return 0;
}
