#pragma once
/// \file
/// A user's own recording as a list of (point cloud, image) file pairs, one pair a frame,
/// and a clean-up for the clouds read from it.
///
/// The list is plain text, one pair a line (paths without spaces; blank lines and `#`
/// comments are skipped), optionally followed by the frame's pose:
///
///   # cloud            image             [T_world_lidar: 12 numbers (3x4) or 16 (4x4), row-major]
///   clouds/0001.pcd    images/0001.png
///   clouds/0002.pcd    images/0002.png   1 0 0 0.52  0 1 0 0.01  0 0 1 0
///
/// or JSON (when the first non-space character is '[' or '{'), either form:
///
///   [{"cloud": "clouds/0001.pcd", "image": "images/0001.png", "pose": [...]}, ...]
///   {"frames": [{"cloud": "clouds/0001.pcd", "image": "images/0001.png"}, ...]}
///
/// where "pose" (optional) is 12 or 16 numbers row-major, or a 3x4 / 4x4 array of rows
/// (other members of a frame are ignored). The pose is the frame's LiDAR in a common world
/// frame (T_world_lidar, from the host's odometry or SLAM); it is read and checked to be
/// rigid, and the calibration does not use it yet. Relative paths are relative to the list
/// file's folder. The listed files are not opened here: their readers report their own errors.
///
/// Errors: IoError when the list cannot be read; FormatError for an empty list, a line
/// without 2, 14 or 18 fields, a missing or empty "cloud" / "image", a pose that is not a
/// number list of the right size or not rigid, naming the file and the line ("sequence list
/// '<path>': line <n>: ...", or the JSON reader's "<path>:<line>:<column>: '<json path>': ...").

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "lcec/core/error.hpp"
#include "lcec/core/point_traits.hpp"
#include "lcec/core/se3.hpp"
#include "lcec/io/detail/file.hpp"
#include "lcec/io/detail/json.hpp"

namespace lcec {

/// One frame of a sequence list: the paths of its point cloud and of its image, and its
/// pose when the list gives one.
struct SequenceEntry {
  std::string cloud, image;
  std::optional<Isometry3d> T_world_lidar = std::nullopt;  ///< the frame's LiDAR in the world frame (see above)
};

namespace detail {

/// A frame's pose from its 12 (3x4) or 16 (4x4) row-major numbers into `pose`; returns
/// why they are not a rigid transform (then `pose` is untouched), or "" when they are.
inline std::string sequence_pose(const std::vector<double>& row_major, Isometry3d& pose) {
  Eigen::MatrixXd M(static_cast<Eigen::Index>(row_major.size() / 4), 4);
  for (std::size_t k = 0; k < row_major.size(); ++k) M(static_cast<Eigen::Index>(k / 4), static_cast<Eigen::Index>(k % 4)) = row_major[k];
  static const std::string kWhat = "pose";
  try {
    pose = isometry_from_matrix(M, kWhat);
    return {};
  } catch (const InvalidArgument& error) {
    return std::string(error.what()).substr(std::string("lcec: ").size() + kWhat.size() + 2);  // drop "lcec: pose: "
  }
}

/// `file` as listed, made relative to `folder` (the list's folder) unless it is absolute.
inline std::string sequence_path(const std::filesystem::path& folder, const std::string& file) {
  const std::filesystem::path p(file);
  return p.is_absolute() ? file : (folder / p).string();
}

/// The pairs of a JSON sequence list.
inline std::vector<SequenceEntry> sequence_from_json(const std::string& text, const std::string& path, const std::filesystem::path& folder) {
  const JsonDocument document = parse_json(text, path);
  const JsonRef root = document.ref();
  JsonRef frames = root;
  if (root.is_object()) {
    frames = root.at("frames");
  } else if (!root.is_array()) {
    root.fail("expected an array of {\"cloud\": ..., \"image\": ...} frames or {\"frames\": [...]}");
  }
  if (!frames.is_array()) frames.fail("expected an array of {\"cloud\": ..., \"image\": ...} frames");
  if (frames.size() == 0) frames.fail("no frames (expected [{\"cloud\": \"a.pcd\", \"image\": \"a.png\"}, ...])");
  std::vector<SequenceEntry> entries;
  entries.reserve(frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const JsonRef frame = frames.at(i);
    if (!frame.is_object()) frame.fail("expected a frame {\"cloud\": ..., \"image\": ...}");
    const JsonRef cloud = frame.at("cloud"), image = frame.at("image");
    if (cloud.string().empty()) cloud.fail("empty path");
    if (image.string().empty()) image.fail("empty path");
    SequenceEntry entry{sequence_path(folder, cloud.string()), sequence_path(folder, image.string()), std::nullopt};
    if (const std::optional<JsonRef> pose = frame.find("pose")) {
      const Eigen::MatrixXd M = pose->matrix();
      const bool flat = M.rows() == 1 && (M.cols() == 12 || M.cols() == 16);
      if (!flat && !((M.rows() == 3 || M.rows() == 4) && M.cols() == 4)) {
        pose->fail("expected 12 or 16 numbers (row-major) or a 3x4 / 4x4 matrix, got " + std::to_string(M.rows()) + "x" +
                   std::to_string(M.cols()));
      }
      std::vector<double> row_major;
      for (Eigen::Index r = 0; r < M.rows(); ++r)
        for (Eigen::Index c = 0; c < M.cols(); ++c) row_major.push_back(M(r, c));
      Isometry3d T;
      const std::string problem = sequence_pose(row_major, T);
      if (!problem.empty()) pose->fail(problem);
      entry.T_world_lidar = T;
    }
    entries.push_back(std::move(entry));
  }
  return entries;
}

/// The pairs of a plain-text sequence list.
inline std::vector<SequenceEntry> sequence_from_text(const std::string& text, const std::string& path, const std::filesystem::path& folder) {
  const std::string source = "sequence list '" + path + "'";
  static const char* const kBlanks = " \t\r\v\f";
  std::vector<SequenceEntry> entries;
  for_each_line(text, [&](const std::string& line, int number) {
    std::vector<std::string> fields;
    std::size_t i = 0;
    for (;;) {
      i = line.find_first_not_of(kBlanks, i);
      // A '#' starts a comment only at the start of a field, so "scan#3.pcd" stays a path.
      if (i == std::string::npos || line[i] == '#') break;
      const std::size_t field_end = std::min(line.size(), line.find_first_of(kBlanks, i));
      fields.push_back(line.substr(i, field_end - i));
      i = field_end;
    }
    if (fields.empty()) return;
    const std::string where = source + ": line " + std::to_string(number);
    if (fields.size() != 2 && fields.size() != 14 && fields.size() != 18) {
      std::string shown;
      for (const std::string& field : fields) shown += (shown.empty() ? "" : " ") + field;
      throw FormatError(where + ": expected 2 fields 'cloud image' (paths without spaces), or 14 / 18 with a 3x4 / 4x4 pose, got " +
                        std::to_string(fields.size()) + ": '" + shown + "'");
    }
    SequenceEntry entry{sequence_path(folder, fields[0]), sequence_path(folder, fields[1]), std::nullopt};
    if (fields.size() > 2) {
      std::vector<double> row_major;
      for (std::size_t k = 2; k < fields.size(); ++k) {
        double value = 0;
        if (!parse_double(fields[k], value) || !std::isfinite(value)) {
          throw FormatError(where + ": pose value " + std::to_string(k - 1) + " '" + fields[k] + "' is not a finite number");
        }
        row_major.push_back(value);
      }
      Isometry3d T;
      const std::string problem = sequence_pose(row_major, T);
      if (!problem.empty()) throw FormatError(where + ": pose: " + problem);
      entry.T_world_lidar = T;
    }
    entries.push_back(std::move(entry));
  });
  if (entries.empty()) throw FormatError(source + ": no frames (expected lines 'cloud_file image_file')");
  return entries;
}

}  // namespace detail

/// Reads a sequence list (plain text or JSON, see the top of this header): the frames'
/// (cloud, image) paths in file order, relative ones resolved against the list's folder.
inline std::vector<SequenceEntry> read_sequence_list(const std::string& path) {
  const std::string text = detail::read_text_file(path, "sequence list");
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  const std::size_t first = text.find_first_not_of(" \t\r\n\v\f", detail::utf8_bom_length(text));
  if (first != std::string::npos && (text[first] == '[' || text[first] == '{')) return detail::sequence_from_json(text, path, folder);
  return detail::sequence_from_text(text, path, folder);
}

namespace detail {
inline bool finite_position(const PointXYZI& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }

template <class Drop>
std::size_t drop_points_if(std::vector<PointXYZI>& cloud, Drop drop) {
  const std::size_t before = cloud.size();
  cloud.erase(std::remove_if(cloud.begin(), cloud.end(), drop), cloud.end());
  return before - cloud.size();
}
}  // namespace detail

/// Removes the points whose x, y or z is not finite (organised PCD clouds mark missing
/// returns with NaN, and the Calibrator refuses them); keeps the others in order. Returns
/// how many it removed.
inline std::size_t drop_non_finite_points(std::vector<PointXYZI>& cloud) {
  return detail::drop_points_if(cloud, [](const PointXYZI& p) { return !detail::finite_position(p); });
}

/// Removes the points an organised cloud uses for "no return": a non-finite x, y or z, or
/// exactly (0, 0, 0) (what Ouster and other drivers write; no return comes from the sensor's
/// own centre). Keeps the others in order; returns how many it removed.
inline std::size_t drop_missing_returns(std::vector<PointXYZI>& cloud) {
  return detail::drop_points_if(cloud, [](const PointXYZI& p) { return !detail::finite_position(p) || (p.x == 0 && p.y == 0 && p.z == 0); });
}

}  // namespace lcec
