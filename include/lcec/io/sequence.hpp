#pragma once
/// \file
/// A user's own recording as a list of (point cloud, image) file pairs, one pair a frame,
/// and a clean-up for the clouds read from it.
///
/// The list is plain text, one pair a line (paths without spaces; blank lines and `#`
/// comments are skipped):
///
///   # cloud            image
///   clouds/0001.pcd    images/0001.png
///   clouds/0002.pcd    images/0002.png
///
/// or JSON (when the first non-space character is '[' or '{'), either form:
///
///   [{"cloud": "clouds/0001.pcd", "image": "images/0001.png"}, ...]
///   {"frames": [{"cloud": "clouds/0001.pcd", "image": "images/0001.png"}, ...]}
///
/// (other members of a frame are ignored). Relative paths are relative to the list file's
/// folder. The listed files are not opened here: their readers report their own errors.
///
/// Errors: IoError when the list cannot be read; FormatError for an empty list, a line
/// without exactly two fields, a missing or empty "cloud" / "image", naming the file and
/// the line ("sequence list '<path>': line <n>: ...", or the JSON reader's
/// "<path>:<line>:<column>: '<json path>': ...").

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "lcec/core/error.hpp"
#include "lcec/core/point_traits.hpp"
#include "lcec/io/detail/file.hpp"
#include "lcec/io/detail/json.hpp"

namespace lcec {

/// One frame of a sequence list: the paths of its point cloud and of its image.
struct SequenceEntry {
  std::string cloud, image;
};

namespace detail {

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
    entries.push_back({sequence_path(folder, cloud.string()), sequence_path(folder, image.string())});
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
    if (fields.size() != 2) {
      std::string shown;
      for (const std::string& field : fields) shown += (shown.empty() ? "" : " ") + field;
      throw FormatError(source + ": line " + std::to_string(number) + ": expected 2 fields 'cloud image' (paths without spaces), got " +
                        std::to_string(fields.size()) + ": '" + shown + "'");
    }
    entries.push_back({sequence_path(folder, fields[0]), sequence_path(folder, fields[1])});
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

/// Removes the points whose x, y or z is not finite (organised PCD clouds mark missing
/// returns with NaN, and the Calibrator refuses them); keeps the others in order. Returns
/// how many it removed.
inline std::size_t drop_non_finite_points(std::vector<PointXYZI>& cloud) {
  const std::size_t before = cloud.size();
  cloud.erase(std::remove_if(cloud.begin(), cloud.end(),
                             [](const PointXYZI& p) { return !(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)); }),
              cloud.end());
  return before - cloud.size();
}

}  // namespace lcec
