#pragma once
/// \file
/// Options of the whole calibration (ARCHITECTURE.md "Data flow"): one nested block per stage, each with the
/// stage's own defaults (the paper's values where the paper gives them, measured values where
/// the classical segmenter needs others; the stage headers say which).

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "lcec/alignment/edge_alignment.hpp"
#include "lcec/core/error.hpp"
#include "lcec/discriminator/scene_discriminator.hpp"
#include "lcec/matching/dpcm.hpp"
#include "lcec/pipeline/prior.hpp"
#include "lcec/pipeline/quality.hpp"
#include "lcec/pose/multi_scene.hpp"
#include "lcec/projection/pinhole_view.hpp"

namespace lcec {

/// What registers the scans before the sparse stage. With a classical segmenter the sparse
/// stage only confirms the view it is given (ARCHITECTURE.md "Measured choices"), so the coarse dense stage is what
/// makes a calibration without a good initial guess possible.
enum class CoarseStage {
  global_search,  ///< the edge alignment's grids around the start, then its LM refinement
  local,          ///< only the edge alignment's LM refinement from the start
  none,           ///< start DPCM at the initial guess (or the front-facing pose) as it is
};

inline const char* to_string(CoarseStage stage) noexcept {
  switch (stage) {
    case CoarseStage::global_search: return "global_search";
    case CoarseStage::local: return "local";
    case CoarseStage::none: return "none";
  }
  return "unknown";
}

struct CalibrationOptions {
  /// Where the camera is believed to be and how far off that may be: the coarse stage's
  /// grids and centre box follow from it (edge_options_for), and a result at or beyond its
  /// bounds is `on_prior_boundary`, not `success`. Unset: the first add_scene() guess with
  /// the default uncertainty (15 deg, 1.5 m), else the default prior (front-facing, at the
  /// cloud's origin).
  std::optional<MountingPrior> prior;
  /// Image-side stages (segmentation, Canny, distance transforms, DPCM) run on images whose
  /// longest side is at most working_max_side pixels and whose area is at most
  /// working_max_pixels, with the intrinsics scaled exactly (Camera::resized); 0 lifts a
  /// limit. The pixel thresholds of the stages were measured on KITTI's 1242x375 (0.47 Mpx),
  /// and the segmenter-bound stages take time in proportion to the area, so larger images are
  /// brought to about that scale (working_size()).
  int working_max_side = 1280;
  long working_max_pixels = 600000;
  /// For camera models other than PinholeCamera (a fisheye, a model of your own), the
  /// image-side stages run on a distortion-free pinhole view of the camera (make_pinhole_view)
  /// brought to the working resolution above; this sizes the view.
  PinholeViewOptions pinhole_view{};
  DiscriminatorOptions discriminator{};
  CoarseStage coarse = CoarseStage::global_search;
  EdgeAlignmentOptions edges{};
  DpcmOptions matching{};
  MultiSceneOptions pose{};
  /// DPCM + multi-scene PnP rounds; each round places the virtual views at the previous
  /// round's estimate (the first at the coarse result).
  int matching_rounds = 2;
  /// Weight of the dense edge residuals (EdgeAlignmentTerm at tau = edge_term_tau_px) in the
  /// joint refinement of Eq. (10); 0 leaves them out.
  double edge_term_weight = 0.0;
  double edge_term_tau_px = 3.0;
  /// The truth-free verdict (pipeline/quality.hpp): a pose it does not vouch for is
  /// `unreliable`, not `success`.
  QualityOptions quality{};
  /// Threads for scenes, views and hypotheses; 0 = hardware concurrency. The result is the
  /// same at any count. Overrides the num_threads of the nested blocks. Except at 1,
  /// the segmenter, depth estimator and camera model are called concurrently (see Calibrator).
  int num_threads = 0;

  /// Throws InvalidArgument naming the bad field (nested blocks name their own).
  void validate() const {
    if (prior) prior->validate();
    if (working_max_side != 0 && working_max_side < 64) {
      throw InvalidArgument("CalibrationOptions::working_max_side must be 0 (full resolution) or >= 64, got " + std::to_string(working_max_side));
    }
    if (working_max_pixels != 0 && working_max_pixels < 64 * 64) {
      throw InvalidArgument("CalibrationOptions::working_max_pixels must be 0 (no limit) or >= 4096, got " + std::to_string(working_max_pixels));
    }
    pinhole_view.validate();
    discriminator.validate();
    edges.validate();
    matching.validate();
    pose.validate();
    if (matching_rounds < 1) {
      throw InvalidArgument("CalibrationOptions::matching_rounds must be >= 1, got " + std::to_string(matching_rounds));
    }
    if (!(edge_term_weight >= 0) || !std::isfinite(edge_term_weight)) {
      throw InvalidArgument("CalibrationOptions::edge_term_weight must be finite and >= 0, got " + std::to_string(edge_term_weight));
    }
    if (!(edge_term_tau_px > 0) || !std::isfinite(edge_term_tau_px)) {
      throw InvalidArgument("CalibrationOptions::edge_term_tau_px must be finite and > 0, got " + std::to_string(edge_term_tau_px));
    }
    quality.validate();
    if (num_threads < 0) throw InvalidArgument("CalibrationOptions::num_threads must be >= 0, got " + std::to_string(num_threads));
  }
};

/// `options` adapted to a LiDAR whose scan has no ring structure (a Livox-style rosette):
/// its points lie several pixels apart in every direction of the edge view, so the LiDAR
/// edges are found at half the view's resolution, and the dense edge term joins the joint
/// refinement at weight 3, because the DPCM correspondences of such sparse views pull the
/// camera centre along the optical axis. Chosen on simulated rosette streets (seeds 1-2: at full
/// resolution and weight 0, 0.19-0.33 deg / 0.15-0.39 m; with these, 0.18-0.21 deg / 0.024-0.038 m).
inline CalibrationOptions non_repetitive_scan_options(CalibrationOptions options = {}) {
  options.edges.lidar.detection_scale = 0.5;
  options.edge_term_weight = 3.0;
  return options;
}

/// `options` adapted to a sparse spinning LiDAR (32 or 16 beams, 1.3-2 deg apart): no column
/// jumps, and PCA directions from other scan lines only (LidarEdgeOptions). At that beam gap
/// the column jumps (car roofs against the buildings behind) are known only to half the gap
/// and made 98 % of a synthetic street's edge points; from the truth the edge objective then
/// ended 1.38 deg / 0.41 m off (32 beams, street 1), 0.33 deg / 0.09 m without them. Chosen
/// on streets 1-2; on streets 3-6 (README): 32 beams 3 of 4 within 0.5 deg / 0.1 m (defaults:
/// 0 of 4), 16 beams 3 of 4. Without horizontal edges the rotation about the camera's x axis
/// rests on the DPCM correspondences: at 16 beams on streets 1-2 it ended 1.5 and 1.2 deg off,
/// every estimate agreeing. The quality report's floor from the line gap
/// (QualityOptions::scan_line_floor: 0.58 deg at 16 beams, 0.38 at 32) keeps such results
/// from `success`.
inline CalibrationOptions sparse_scan_options(CalibrationOptions options = {}) {
  options.edges.lidar.jumps.vertical_jumps = false;
  options.edges.lidar.direction_across_scan_lines = true;
  return options;
}

/// The working resolution of a width x height camera under `options`' limits: the largest
/// size of the same aspect ratio (each side rounded) with the longest side at most
/// working_max_side and the area at most working_max_pixels; the camera's own size when it
/// is within both.
struct WorkingSize {
  int width = 0, height = 0;
};
inline WorkingSize working_size(int width, int height, const CalibrationOptions& options) {
  double scale = 1.0;
  const int longest = std::max(width, height);
  if (options.working_max_side > 0 && longest > options.working_max_side) {
    scale = static_cast<double>(options.working_max_side) / static_cast<double>(longest);
  }
  const double area = static_cast<double>(width) * static_cast<double>(height);
  if (options.working_max_pixels > 0 && area * scale * scale > static_cast<double>(options.working_max_pixels)) {
    scale = std::sqrt(static_cast<double>(options.working_max_pixels) / area);
  }
  if (scale >= 1.0) return {width, height};
  // Rounding may push the area a pixel row over the budget; floor the sides then.
  const auto side = [&](int n) { return std::max(1, static_cast<int>(std::floor(n * scale + 0.5))); };
  WorkingSize size{side(width), side(height)};
  if (options.working_max_pixels > 0 && static_cast<double>(size.width) * size.height > static_cast<double>(options.working_max_pixels)) {
    size = {std::max(1, static_cast<int>(std::floor(width * scale))), std::max(1, static_cast<int>(std::floor(height * scale)))};
  }
  return size;
}

}  // namespace lcec
