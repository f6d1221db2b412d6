// Plugging your own segmenter and depth estimator into lcec::Calibrator: both are plain
// callables (segmentation/concepts.hpp), here lambdas, checked at compile time. Runs on a
// short synthetic street sequence and prints the calibration error against its truth.
//
//   lcec_custom_segmenter [--scenes N]     (default 3)
//
// The depth estimator below cheats: it returns the simulator's exact depth. A real one is a
// neural network; the sketch at the end shows how to wrap one (ONNX Runtime) in your own
// code, so that lcec itself never depends on it.
#include <lcec/core/metrics.hpp>
#include <lcec/pipeline/calibrator.hpp>
#include <lcec/segmentation/graph_segmenter.hpp>
#include <lcec/sim/street.hpp>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

namespace {

/// FNV-1a over the pixels: the Calibrator hands the estimator its own copy of each image,
/// so the image is recognised by content, not by address.
std::uint64_t fingerprint(const lcec::Image<lcec::Rgb8>& image) {
  std::uint64_t h = 14695981039346656037ULL;
  for (std::size_t i = 0; i < image.size(); ++i) {
    for (const std::uint8_t byte : {image.data()[i].r, image.data()[i].g, image.data()[i].b}) h = (h ^ byte) * 1099511628211ULL;
  }
  return h;
}

/// "Depth estimation" by lookup of the simulator's depth maps, answered as inverse depth
/// (what monocular networks such as MiDaS give; any monotone scale is fine), 0 for the sky.
struct SimulatorDepth {
  std::vector<std::pair<std::uint64_t, lcec::Image<float>>> maps;

  void add(const lcec::Image<lcec::Rgb8>& image, const lcec::Image<float>& depth) {
    lcec::Image<float> inverse(depth.width(), depth.height());
    for (std::size_t i = 0; i < depth.size(); ++i) inverse.data()[i] = depth.data()[i] > 0 ? 1.0f / depth.data()[i] : 0.0f;
    maps.emplace_back(fingerprint(image), std::move(inverse));
  }

  lcec::Image<float> operator()(const lcec::Image<lcec::Rgb8>& image) const {
    const std::uint64_t key = fingerprint(image);
    for (const auto& [k, map] : maps) {
      if (k == key) return map;
    }
    // An image it has not seen: a flat map carries no depth edges, so nothing is matched.
    return lcec::Image<float>(image.width(), image.height(), 1, 0.0f);
  }
};

}  // namespace

int main(int argc, char** argv) {
  int scenes = 3;
  if (argc == 3 && std::string(argv[1]) == "--scenes") scenes = std::atoi(argv[2]);
  if (argc != 1 && !(argc == 3 && scenes >= 1 && scenes <= 20)) {
    std::cerr << "usage: lcec_custom_segmenter [--scenes N]   (N in 1..20)\n";
    return 2;
  }

  lcec::sim::StreetOptions street;
  street.scenes = scenes;
  const lcec::sim::StreetSequence sequence = lcec::sim::make_street_sequence(street);

  // A segmenter: Felzenszwalb-Huttenlocher with coarser camera segments, and a threshold on
  // top that drops thin slivers (masks whose box is under 12 px on a side). Any callable
  // `std::vector<Mask>(const Image<float>&, ImageKind)` works; `kind` tells the camera image,
  // the estimated depth and the two LiDAR projections apart.
  lcec::GraphSegmenterOptions graph_options;
  graph_options.scale_camera_rgb = 400.0;
  const auto segmenter = [graph = lcec::GraphSegmenter{graph_options}](const lcec::Image<float>& image, lcec::ImageKind kind) {
    std::vector<lcec::Mask> masks = graph(image, kind);
    masks.erase(std::remove_if(masks.begin(), masks.end(), [](const lcec::Mask& m) { return m.box.width < 12 || m.box.height < 12; }),
                masks.end());
    return masks;
  };

  // A depth estimator: any callable `Image<float>(const Image<Rgb8>&)`. With one, the
  // spatial pathway (depth masks matched against the LiDAR depth projection) is on.
  SimulatorDepth simulator_depth;
  for (const lcec::sim::SimScene& scene : sequence.scenes) simulator_depth.add(scene.image, scene.depth);
  const auto depth = [&simulator_depth](const lcec::Image<lcec::Rgb8>& image) { return simulator_depth(image); };

  lcec::Calibrator<double, decltype(segmenter), decltype(depth)> calibrator(sequence.camera, lcec::CalibrationOptions{}, segmenter, depth);
  for (const lcec::sim::SimScene& scene : sequence.scenes) calibrator.add_scene(scene.cloud, scene.image);
  const lcec::CalibrationResult<double> result = calibrator.solve();

  std::cout << scenes << " synthetic scenes, custom segmenter + simulator depth: " << lcec::to_string(result.status)
            << (result.reason.empty() ? "" : " (" + result.reason + ")") << "\n"
            << "views: " << result.n_intensity << " intensity, " << result.n_depth << " depth; correspondences: " << result.correspondences
            << "\n"
            << lcec::calibration_error(result.T_camera_lidar, sequence.T_camera_lidar) << "\n";
  return result.ok() ? 0 : 3;
}

// A callable of the wrong shape is refused when the Calibrator is instantiated, e.g.
//   const auto bad = [](const lcec::Image<float>& image) { return std::vector<lcec::Mask>{}; };  // no ImageKind
//   lcec::Calibrator<double, decltype(bad)> calibrator(camera, {}, bad);
// and g++ 12 prints first
//   lcec/segmentation/concepts.hpp:42:17: error: static assertion failed: lcec: a Segmenter must be
//   callable as `std::vector<lcec::Mask> operator()(const lcec::Image<float>& image, lcec::ImageKind kind)
//   const` (image: 1-3 channels in [0, 1]).
// then the follow-on "no match for call to ..." errors from where the stages call it.
// A depth estimator that takes `Image<float>` instead of `Image<Rgb8>` gets
//   error: static assertion failed: lcec: a DepthEstimator must be callable as `lcec::Image<float>
//   operator()(const lcec::Image<lcec::Rgb8>& rgb) const` (relative depth, any monotone scale), or be lcec::NoDepthEstimator.
//
// Wrapping a neural model (sketch; your code links ONNX Runtime, lcec does not):
//
//   struct OnnxSegmenter {
//     std::shared_ptr<Ort::Session> session;  // shared: the Calibrator copies its callables
//     std::vector<lcec::Mask> operator()(const lcec::Image<float>& image, lcec::ImageKind kind) const {
//       // 1. Input tensor: NCHW float, the image's channels (1 for LiDAR views and depth, 3 for
//       //    RGB; values in [0, 1]), resized / normalised as the model was trained.
//       std::array<std::int64_t, 4> shape{1, image.channels(), image.height(), image.width()};
//       std::vector<float> input = to_nchw(image);  // your resize + mean / std
//       Ort::Value tensor = Ort::Value::CreateTensor<float>(memory_info, input.data(), input.size(), shape.data(), 4);
//       // 2. Run: Ort::Session::Run is safe to call from several threads at once, which the
//       //    Calibrator does (scenes and views in parallel).
//       auto outputs = session->Run(Ort::RunOptions{}, input_names, &tensor, 1, output_names, 1);
//       // 3. Output masks (K x H x W scores, e.g. SAM or Mask R-CNN): threshold each at 0.5,
//       //    scale back to the image's size, and turn each into an lcec::Mask (a plain struct:
//       //    the bounding box, its bits row by row, the area; or masks_from_labels on a label image).
//       return masks_from_model_output(outputs[0], image.width(), image.height());
//     }
//   };
//   // a monocular depth network (MiDaS, Depth Anything) the same way: Rgb8 -> NCHW float,
//   // Run, the H x W inverse-depth output resized to the image -> Image<float>.
//   lcec::Calibrator<double, OnnxSegmenter, OnnxDepth> calibrator(camera, options, OnnxSegmenter{session}, OnnxDepth{depth_session});
