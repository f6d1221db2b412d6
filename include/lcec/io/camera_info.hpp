#pragma once
/// \file
/// Camera intrinsics from the kinds of file a user is likely to have at hand, told apart by
/// their content (not by the extension):
///
///  - OpenCalib JSON, when the first non-space character is '{' (read_opencalib_intrinsics).
///  - OpenCV YAML as cv::FileStorage writes it (the results of calibrateCamera and
///    fisheye::calibrate as OpenCV's samples save them), when the first line is OpenCV's
///    `%YAML:1.0` (standard YAML writes `%YAML 1.2`) or a key holds an `!!opencv-matrix`:
///
///      %YAML:1.0
///      ---
///      image_width: 1280
///      image_height: 720
///      camera_matrix: !!opencv-matrix              # or cameraMatrix, K
///         rows: 3
///         cols: 3
///         dt: d
///         data: [ 900., 0., 640.5, 0., 901., 360.25, 0., 0., 1. ]
///      distortion_coefficients: !!opencv-matrix    # or dist_coeffs, distCoeffs, D
///         rows: 1
///         cols: 5
///         dt: d
///         data: [ -0.1, 0.01, 0.001, -0.002, 0. ]
///
///    cv::FileStorage does not record which model the coefficients are for: they are
///    radial-tangential, in OpenCV's order as for plain text below, unless `fisheye_model: 1`
///    (as OpenCV's camera_calibration tutorial writes it) or `distortion_model: equidistant`
///    (or `fisheye`) makes them cv::fisheye's k1 k2 k3 k4. Exactly 4 coefficients with
///    neither key are refused: that is what fisheye::calibrate gives, and read as k1 k2 p1 p2
///    they would make a wrong camera. An `!!opencv-matrix` must have rows and cols.
///  - ROS `sensor_msgs/CameraInfo` YAML as camera_calibration and camera_info_manager write
///    it, when the file has a `camera_matrix:` key:
///
///      image_width: 1280
///      image_height: 720
///      camera_name: narrow_stereo
///      camera_matrix:
///        rows: 3
///        cols: 3
///        data: [900, 0, 640.5, 0, 901, 360.25, 0, 0, 1]
///      distortion_model: plumb_bob              # or rational_polynomial, equidistant
///      distortion_coefficients:
///        rows: 1
///        cols: 5
///        data: [-0.1, 0.01, 0.001, -0.002, 0]   # k1 k2 p1 p2 k3 (rational: + k4 k5 k6)
///
///    `equidistant` (or `fisheye`) is the Kannala-Brandt fisheye, coefficients k1 k2 k3 k4
///    (core/fisheye.hpp), which only read_camera_model returns. Both kinds of YAML are read
///    as this subset: top-level `key: value` lines (a `%` directive and `---` skipped, an
///    `!!` tag after the key set aside), one level of nested `key: value` lines, flow lists
///    `[...]` (which may span lines), quoted scalars and `#` comments. Other keys
///    (rectification_matrix, projection_matrix, ...) are ignored.
///  - Plain text, otherwise: the 9 numbers of K row-major, then optionally the distortion
///    coefficients in OpenCV's order (k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 s3 s4 [tx ty]]]]),
///    separated by whitespace, commas or line breaks; `#` starts a comment:
///
///      900 0 640.5
///      0 901 360.25
///      0 0 1
///      -0.1 0.01 0.001 -0.002   # k1 k2 p1 p2
///
/// PinholeCamera models OpenCV's radial-tangential distortion k1 k2 p1 p2 k3 only, so more
/// coefficients (rational k4 k5 k6, thin prism, tilt) are accepted only when they are zero.
/// K must be [fx 0 cx; 0 fy cy; 0 0 1] with fx, fy > 0 (1e-9 tolerance on the fixed entries),
/// for the fisheye as well (cv::fisheye's skew is not modelled).
///
/// Errors: IoError when the file cannot be read; FormatError
/// "camera intrinsics file '<path>' (<format>): line <n>: <problem>" for bad content (the
/// OpenCalib reader's own messages for JSON), and from read_camera_intrinsics for a fisheye
/// file; InvalidArgument for a negative width or height, or a bad max_incidence_deg.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <initializer_list>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "lcec/core/camera.hpp"
#include "lcec/core/error.hpp"
#include "lcec/core/finite.hpp"
#include "lcec/core/fisheye.hpp"
#include "lcec/io/detail/file.hpp"
#include "lcec/io/detail/json.hpp"  // parse_double: locale-independent number parsing
#include "lcec/io/opencalib.hpp"

namespace lcec {

/// The camera of an intrinsics file as read_camera_model reads it: a pinhole with
/// radial-tangential distortion, or a Kannala-Brandt fisheye. `kind` says which member
/// holds it; the other is default-constructed.
struct CameraModel {
  enum class Kind { pinhole, fisheye };
  Kind kind = Kind::pinhole;
  PinholeCamerad pinhole;        ///< the camera when kind == Kind::pinhole
  KannalaBrandtCamerad fisheye;  ///< the camera when kind == Kind::fisheye
};

namespace detail {

/// Throws FormatError "<source>: line <line>: <problem>" ("<source>: <problem>" for line 0).
[[noreturn]] inline void intrinsics_fail(const std::string& source, int line, const std::string& problem) {
  throw FormatError(source + (line > 0 ? ": line " + std::to_string(line) : std::string()) + ": " + problem);
}

/// "640x480", with '?' for a side that is not known (0).
inline std::string intrinsics_size_text(int width, int height) {
  return (width > 0 ? std::to_string(width) : std::string("?")) + "x" + (height > 0 ? std::to_string(height) : std::string("?"));
}

/// A finite number from `token`; `what` names it in the FormatError otherwise, `hint` is
/// appended to the message when the token is not a number at all.
inline double intrinsics_number(const std::string& token, const std::string& source, int line, const std::string& what,
                                const std::string& hint = {}) {
  std::string_view text(token);
  // parse_double (from_chars) refuses a leading '+', which hand-written files do contain.
  if (text.size() > 1 && text.front() == '+' && text[1] != '+' && text[1] != '-') text.remove_prefix(1);
  double value = 0;
  if (!parse_double(text, value)) {
    const bool numeric = !text.empty() && text.find_first_not_of("+-0123456789.eE") == std::string_view::npos;
    intrinsics_fail(source, line, what + " '" + token + "' is " + (numeric ? "out of the double range" : "not a number" + hint));
  }
  if (!std::isfinite(value)) intrinsics_fail(source, line, what + " '" + token + "' is not a finite number");
  return value;
}

/// True for a number of coefficients OpenCV's radial-tangential model has; the message part
/// below says which.
inline bool opencv_coefficient_count(std::size_t count) {
  return count == 0 || count == 4 || count == 5 || count == 8 || count == 12 || count == 14;
}
inline constexpr const char* kOpenCvCoefficientCounts =
    "expected 0, 4, 5, 8, 12 or 14 (OpenCV's order: k1 k2 p1 p2 [k3 [k4 k5 k6 [s1 s2 s3 s4 [tx ty]]]])";

/// Coefficients in OpenCV's order (k1 k2 p1 p2 k3 k4 k5 k6 s1 s2 s3 s4 tx ty) as the
/// camera's radial-tangential model. The caller has checked the count (at most 14).
inline RadTanDistortion<double> intrinsics_distortion(const std::vector<double>& c, const std::string& source, int line) {
  static const char* const kNames[] = {"k1", "k2", "p1", "p2", "k3", "k4", "k5", "k6", "s1", "s2", "s3", "s4", "tx", "ty"};
  for (std::size_t i = 5; i < c.size() && i < 14; ++i) {
    if (c[i] != 0) {
      intrinsics_fail(source, line,
                      std::string("distortion coefficient ") + kNames[i] + " = " + message_number(c[i]) +
                          " is not zero, but PinholeCamera models only k1 k2 p1 p2 k3 (OpenCV's radial-tangential distortion)");
    }
  }
  RadTanDistortion<double> d;
  if (c.size() > 0) d.k1 = c[0];
  if (c.size() > 1) d.k2 = c[1];
  if (c.size() > 2) d.p1 = c[2];
  if (c.size() > 3) d.p2 = c[3];
  if (c.size() > 4) d.k3 = c[4];
  return d;
}

/// Checks that K is [fx 0 cx; 0 fy cy; 0 0 1] with fx, fy > 0, as `camera` (the class, for
/// the messages) needs it; `line` is where K is in the file (0: not known).
inline void intrinsics_check_K(const Eigen::Matrix3d& K, const char* camera, const std::string& source, int line) {
  constexpr double kTolerance = 1e-9;
  if (!all_finite(K)) intrinsics_fail(source, line, "K has a non-finite entry");
  if (std::abs(K(2, 0)) > kTolerance || std::abs(K(2, 1)) > kTolerance || std::abs(K(2, 2) - 1) > kTolerance) {
    intrinsics_fail(source, line,
                    "the last row of K must be [0 0 1], got [" + message_number(K(2, 0)) + " " + message_number(K(2, 1)) + " " +
                        message_number(K(2, 2)) + "]");
  }
  if (std::abs(K(1, 0)) > kTolerance) intrinsics_fail(source, line, "K(1,0) must be 0, got " + message_number(K(1, 0)));
  if (std::abs(K(0, 1)) > kTolerance) {
    intrinsics_fail(source, line, "the skew K(0,1) must be 0 (" + std::string(camera) + " has no skew), got " + message_number(K(0, 1)));
  }
  if (!(K(0, 0) > 0)) intrinsics_fail(source, line, "fx = K(0,0) must be > 0, got " + message_number(K(0, 0)));
  if (!(K(1, 1) > 0)) intrinsics_fail(source, line, "fy = K(1,1) must be > 0, got " + message_number(K(1, 1)));
}

/// make(), a camera constructor's call, with the lcec::Error it throws as a FormatError
/// naming the file at `line`.
template <class Make>
auto intrinsics_construct(Make&& make, const std::string& source, int line) -> decltype(make()) {
  try {
    return make();
  } catch (const Error& error) {
    std::string message = error.what();
    if (message.rfind("lcec: ", 0) == 0) message.erase(0, 6);
    intrinsics_fail(source, line, message);
  }
}

/// The pinhole camera of K; `line` is where K is in the file (0: not known).
inline PinholeCamerad intrinsics_camera(const Eigen::Matrix3d& K, int width, int height, const RadTanDistortion<double>& distortion,
                                        const std::string& source, int line) {
  intrinsics_check_K(K, "PinholeCamera", source, line);
  // Everything the constructor checks is checked above or by the callers; the conversion
  // only keeps a future check from escaping as an InvalidArgument that does not name the file.
  return intrinsics_construct([&] { return PinholeCamerad(K(0, 0), K(1, 1), K(0, 2), K(1, 2), width, height, distortion); }, source, line);
}

/// Index of the first character that is neither whitespace nor a UTF-8 byte-order mark.
inline std::size_t intrinsics_first_char(const std::string& text) {
  const std::size_t first = text.find_first_not_of(" \t\r\n\v\f", utf8_bom_length(text));
  return first == std::string::npos ? text.size() : first;
}

// ---------------------------------------------------------------------------------------
// ROS CameraInfo and OpenCV YAML

/// One `key: value` line of the YAML subset. A flow list continued over several lines is
/// joined into one value. `key` is empty for a nested line that is not `key: value` (an
/// error only when a key that is read holds it). `tag` is the `!!tag` that begins a
/// top-level value, without the "!!".
struct YamlLine {
  std::string key, value, tag;
  int line = 0;
  std::size_t indent = 0;
};

/// A top-level key and the lines nested under it.
struct YamlEntry {
  YamlLine head;
  std::vector<YamlLine> children;
};

/// The top-level keys of a CameraInfo or OpenCV YAML file; typed accessors fail naming the
/// line.
class CameraInfoYaml {
 public:
  /// Parses `text`; `source` names it in error messages.
  static CameraInfoYaml parse(const std::string& text, const std::string& source) {
    CameraInfoYaml yaml;
    yaml.source_ = source;
    YamlLine pending;  // a flow list whose ']' is still to come
    int depth = 0;     // its bracket depth
    for_each_line(text, [&](const std::string& text_line, int number) {
      std::string content = strip_comment(text_line);
      if (!content.empty() && content.back() == '\r') content.pop_back();

      if (depth > 0) {
        pending.value += " " + trim(content);
        depth += bracket_balance(content);
        if (depth < 0) yaml.fail(number, "unbalanced ']' in the list of \"" + pending.key + "\"");
        if (depth == 0) yaml.add(std::move(pending));
        return;
      }
      const std::size_t indent = content.find_first_not_of(" \t");
      if (indent == std::string::npos) return;  // blank or comment only
      if (content.find('\t') < indent) yaml.fail(number, "a tab in the indentation (YAML allows spaces only)");
      const std::string body = trim(content.substr(indent));
      if (indent == 0 && (body == "---" || body.front() == '%')) return;  // document start, directive

      YamlLine line;
      line.line = number;
      line.indent = indent;
      const std::size_t colon = key_colon(body);
      if (colon == std::string::npos || colon == 0) {
        if (indent == 0) yaml.fail(number, "expected 'key: value', got '" + body + "'");
        line.value = body;
      } else {
        line.key = unquote(trim(body.substr(0, colon)));
        line.value = trim(body.substr(colon + 1));
      }
      if (indent == 0 && line.value.compare(0, 2, "!!") == 0) {  // OpenCV's "camera_matrix: !!opencv-matrix"
        const std::size_t end = std::min(line.value.size(), line.value.find_first_of(" \t"));
        line.tag = line.value.substr(2, end - 2);
        line.value = trim(line.value.substr(end));
      }
      depth = line.value.empty() || line.value.front() != '[' ? 0 : bracket_balance(line.value);
      if (depth < 0) yaml.fail(number, "unbalanced ']' in the list of \"" + line.key + "\"");
      if (depth > 0) {
        pending = std::move(line);
        return;
      }
      yaml.add(std::move(line));
    });
    if (depth > 0) yaml.fail(pending.line, "the list '[' of \"" + pending.key + "\" is never closed with ']'");
    return yaml;
  }

  const std::string& source() const noexcept { return source_; }

  /// The top-level key `key`, or nullptr.
  const YamlEntry* find(const std::string& key) const {
    for (const YamlEntry& entry : entries_) {
      if (entry.head.key == key) return &entry;
    }
    return nullptr;
  }

  /// The one of the top-level keys `names` (names of one thing) the file has, or nullptr;
  /// two of them fail, as they may disagree.
  const YamlEntry* find_one_of(std::initializer_list<const char*> names) const {
    const YamlEntry* found = nullptr;
    for (const char* name : names) {
      const YamlEntry* entry = find(name);
      if (entry == nullptr) continue;
      if (found != nullptr) {
        const bool entry_first = entry->head.line < found->head.line;
        const YamlLine& first = entry_first ? entry->head : found->head;
        const YamlLine& second = entry_first ? found->head : entry->head;
        fail(second.line, "\"" + first.key + "\" (line " + std::to_string(first.line) + ") and \"" + second.key + "\" (line " +
                              std::to_string(second.line) + ") name the same thing: give one");
      }
      found = entry;
    }
    return found;
  }

  [[noreturn]] void fail(int line, const std::string& problem) const { intrinsics_fail(source_, line, problem); }

  /// The value of a top-level key that holds a plain scalar (quotes removed).
  std::string scalar(const YamlEntry& entry) const {
    if (!entry.children.empty()) fail(entry.children.front().line, "\"" + entry.head.key + "\": expected a single value, got nested lines");
    if (!entry.head.tag.empty()) fail(entry.head.line, "\"" + entry.head.key + "\": expected a plain value, got a !!" + entry.head.tag);
    return unquote(entry.head.value);
  }

  /// A value that must be an integer in [0, INT_MAX]; `name` names it in messages.
  int integer(const YamlLine& line, const std::string& name) const {
    const double value = intrinsics_number(line.value, source_, line.line, "\"" + name + "\":");
    if (!(value >= 0 && value <= static_cast<double>(std::numeric_limits<int>::max())) || value != std::floor(value)) {
      fail(line.line, "\"" + name + "\": expected a non-negative integer, got '" + line.value + "'");
    }
    return static_cast<int>(value);
  }

  /// As integer() for a top-level key holding a scalar.
  int integer(const YamlEntry& entry) const {
    (void)scalar(entry);  // no nested lines
    return integer(entry.head, entry.head.key);
  }

  /// A flow list of numbers "[a, b, ...]" (may be empty).
  std::vector<double> list(const YamlLine& line, const std::string& name) const {
    const std::string& v = line.value;
    if (v.size() < 2 || v.front() != '[' || v.back() != ']') fail(line.line, "\"" + name + "\": expected a list [a, b, ...], got '" + v + "'");
    const std::string inner = v.substr(1, v.size() - 2);
    if (inner.find_first_of("[]") != std::string::npos) fail(line.line, "\"" + name + "\": expected a flat list of numbers, got nested lists");
    std::vector<double> values;
    if (trim(inner).empty()) return values;
    std::size_t begin = 0;
    for (;;) {
      const std::size_t comma = inner.find(',', begin);
      const std::string element = trim(inner.substr(begin, comma == std::string::npos ? std::string::npos : comma - begin));
      const std::string what = "\"" + name + "\": element " + std::to_string(values.size() + 1);
      if (element.empty()) fail(line.line, what + " is empty");
      values.push_back(intrinsics_number(element, source_, line.line, what));
      if (comma == std::string::npos) break;
      begin = comma + 1;
    }
    return values;
  }

  /// A nested block {rows: r, cols: c, data: [...]} (rows, cols optional, but not in an
  /// !!opencv-matrix): its data, and the line of "data". Checks that data has rows * cols
  /// numbers.
  std::vector<double> matrix(const YamlEntry& entry, int& data_line) const {
    const std::string& key = entry.head.key;
    const bool opencv_matrix = entry.head.tag == "opencv-matrix";
    if (!entry.head.tag.empty() && !opencv_matrix) {
      fail(entry.head.line, "\"" + key + "\": expected a matrix (an !!opencv-matrix or no tag), got a !!" + entry.head.tag);
    }
    if (!entry.head.value.empty()) {
      fail(entry.head.line, "\"" + key + "\": expected nested 'rows', 'cols' and 'data' lines, got the value '" + entry.head.value + "'");
    }
    if (entry.children.empty()) fail(entry.head.line, "\"" + key + "\": expected nested 'rows', 'cols' and 'data' lines, got none");
    const std::size_t indent = entry.children.front().indent;
    for (std::size_t i = 0; i < entry.children.size(); ++i) {
      const YamlLine& child = entry.children[i];
      if (child.indent != indent) fail(child.line, "\"" + key + "\": nested lines must be indented alike (deeper nesting is not supported)");
      if (child.key.empty()) fail(child.line, "\"" + key + "\": expected 'key: value', got '" + child.value + "'");
      for (std::size_t j = 0; j < i; ++j) {
        if (entry.children[j].key == child.key) {
          fail(child.line, "\"" + key + "." + child.key + "\" is given twice (lines " + std::to_string(entry.children[j].line) + " and " +
                               std::to_string(child.line) + ")");
        }
      }
    }
    const YamlLine* data = child(entry, "data");
    if (data == nullptr) fail(entry.head.line, "\"" + key + "\": missing nested key \"data\"");
    std::vector<double> values = list(*data, key + ".data");
    const YamlLine* rows = child(entry, "rows");
    const YamlLine* cols = child(entry, "cols");
    if (opencv_matrix && (rows == nullptr || cols == nullptr)) {
      fail(entry.head.line, "\"" + key + "\": an !!opencv-matrix needs nested 'rows' and 'cols', \"" + (rows == nullptr ? "rows" : "cols") +
                                "\" is missing");
    }
    if (rows != nullptr && cols != nullptr) {
      const int r = integer(*rows, key + ".rows"), c = integer(*cols, key + ".cols");
      if (static_cast<long long>(r) * c != static_cast<long long>(values.size())) {
        fail(data->line, "\"" + key + "\": rows x cols is " + std::to_string(r) + "x" + std::to_string(c) + " but data has " +
                             std::to_string(values.size()) + " numbers");
      }
    }
    data_line = data->line;
    return values;
  }

 private:
  static std::string trim(const std::string& text) {
    const std::size_t first = text.find_first_not_of(" \t\r");
    if (first == std::string::npos) return {};
    return text.substr(first, text.find_last_not_of(" \t\r") - first + 1);
  }

  static std::string unquote(const std::string& text) {
    if (text.size() >= 2 && (text.front() == '"' || text.front() == '\'') && text.back() == text.front()) {
      return text.substr(1, text.size() - 2);
    }
    return text;
  }

  /// `raw` up to a '#' that starts a comment: outside quotes, at the start or after a blank
  /// (YAML's rule, so that "a#b" stays a value).
  static std::string strip_comment(const std::string& raw) {
    char quote = 0;
    for (std::size_t i = 0; i < raw.size(); ++i) {
      const char c = raw[i];
      if (quote != 0) {
        if (quote == '"' && c == '\\') {
          ++i;  // an escaped character, maybe a '"'
        } else if (c == quote) {
          quote = 0;
        }
      } else if (c == '"' || c == '\'') {
        quote = c;
      } else if (c == '#' && (i == 0 || raw[i - 1] == ' ' || raw[i - 1] == '\t')) {
        return raw.substr(0, i);
      }
    }
    return raw;
  }

  /// Position of the ':' that ends a key: the first one outside quotes followed by a blank
  /// or the end of the line.
  static std::size_t key_colon(const std::string& body) {
    char quote = 0;
    for (std::size_t i = 0; i < body.size(); ++i) {
      const char c = body[i];
      if (quote != 0) {
        if (c == quote) quote = 0;
      } else if (c == '"' || c == '\'') {
        quote = c;
      } else if (c == ':' && (i + 1 == body.size() || body[i + 1] == ' ' || body[i + 1] == '\t')) {
        return i;
      }
    }
    return std::string::npos;
  }

  /// Number of '[' minus number of ']' outside quotes.
  static int bracket_balance(const std::string& text) {
    int balance = 0;
    char quote = 0;
    for (const char c : text) {
      if (quote != 0) {
        if (c == quote) quote = 0;
      } else if (c == '"' || c == '\'') {
        quote = c;
      } else if (c == '[') {
        ++balance;
      } else if (c == ']') {
        --balance;
      }
    }
    return balance;
  }

  void add(YamlLine line) {
    if (line.indent == 0) {
      if (const YamlEntry* previous = find(line.key)) {
        fail(line.line, "key \"" + line.key + "\" is given twice (lines " + std::to_string(previous->head.line) + " and " +
                            std::to_string(line.line) + ")");
      }
      YamlEntry entry;
      entry.head = std::move(line);
      entries_.push_back(std::move(entry));
      return;
    }
    if (entries_.empty()) fail(line.line, "an indented line before the first top-level key");
    entries_.back().children.push_back(std::move(line));
  }

  /// The nested line `key` of a block, or nullptr.
  static const YamlLine* child(const YamlEntry& entry, const std::string& key) {
    for (const YamlLine& line : entry.children) {
      if (line.key == key) return &line;
    }
    return nullptr;
  }

  std::string source_;
  std::vector<YamlEntry> entries_;
};

/// True when a line of `text` (leading blanks allowed) is a `camera_matrix:` key.
inline bool has_camera_matrix_key(const std::string& text) {
  static const std::string kKey = "camera_matrix";
  bool found = false;
  for_each_line(text, [&found](const std::string& line, int) {
    std::size_t i = line.find_first_not_of(" \t");
    if (found || i == std::string::npos || line.compare(i, kKey.size(), kKey) != 0) return;
    i = line.find_first_not_of(" \t", i + kKey.size());
    found = i != std::string::npos && line[i] == ':';
  });
  return found;
}

/// True for a file cv::FileStorage wrote: its first line is OpenCV's `%YAML:1.0` directive,
/// or a top-level key holds an `!!opencv-matrix` (a file whose first lines were cut off).
inline bool is_opencv_yaml(const std::string& text) {
  static const std::string kTag = "!!opencv-matrix";
  bool found = false;
  for_each_line(text, [&found](const std::string& line, int number) {
    if (found || line.empty() || line[0] == ' ' || line[0] == '#') return;
    const std::size_t tag = line.find(kTag);
    const std::size_t before = tag == std::string::npos || tag == 0 ? std::string::npos : line.find_last_not_of(" \t", tag - 1);
    found = (number == 1 && line.rfind("%YAML:", 0) == 0) || (before != std::string::npos && line[before] == ':');
  });
  return found;
}

/// The distortion model a YAML file states for its coefficients.
struct YamlDistortionModel {
  std::string stated;  // the key and value that state it ("distortion_model plumb_bob"); empty: none
  int line = 0;        // their line
  bool fisheye = false;
};

/// The model of a YAML file's `coefficients` (the "data" at `coefficients_line`) from its
/// distortion_model, and for an OpenCV file its fisheye_model (which OpenCV's
/// camera_calibration tutorial writes); checks the number of coefficients against it.
inline YamlDistortionModel yaml_distortion_model(const CameraInfoYaml& yaml, bool opencv, const std::vector<double>& coefficients,
                                                 int coefficients_line) {
  const std::size_t count = coefficients.size();
  bool all_zero = true;
  for (const double c : coefficients) all_zero = all_zero && c == 0;
  YamlDistortionModel model;
  std::size_t most = 0;
  const YamlEntry* named = yaml.find("distortion_model");
  if (named != nullptr) {
    const std::string name = yaml.scalar(*named);
    model.stated = "distortion_model " + name;
    model.line = named->head.line;
    if (name == "plumb_bob") {
      most = 5;
    } else if (name == "rational_polynomial") {
      most = 8;
    } else if (name == "equidistant" || name == "fisheye") {
      model.fisheye = true;
      most = 4;
    } else if (name.empty() && all_zero) {
      most = count;  // camera_info_manager's "not calibrated": no distortion
    } else {
      yaml.fail(model.line, "distortion_model \"" + name +
                                "\" is not supported (expected plumb_bob or rational_polynomial for radial-tangential "
                                "distortion, equidistant or fisheye for the Kannala-Brandt fisheye)");
    }
  }
  const YamlEntry* flag = opencv ? yaml.find("fisheye_model") : nullptr;
  if (flag != nullptr) {
    const int value = yaml.integer(*flag);
    if (value > 1) yaml.fail(flag->head.line, "\"fisheye_model\": expected 0 or 1, got " + std::to_string(value));
    if (named != nullptr && (value == 1) != model.fisheye) {
      yaml.fail(flag->head.line, "fisheye_model " + std::to_string(value) + " contradicts " + model.stated + " (line " +
                                     std::to_string(model.line) + ")");
    }
    if (named == nullptr) {
      model.stated = "fisheye_model " + std::to_string(value);
      model.line = flag->head.line;
      model.fisheye = value == 1;
      most = 4;  // for the fisheye; 0 is the radial-tangential model checked below
    }
  }
  if (named == nullptr && !model.fisheye) {
    if (!opencv) {
      if (!all_zero) {
        yaml.fail(coefficients_line, "distortion_coefficients without a distortion_model (expected plumb_bob or rational_polynomial)");
      }
      return model;
    }
    if (!opencv_coefficient_count(count)) {
      yaml.fail(coefficients_line, std::to_string(count) + " distortion coefficients, " + kOpenCvCoefficientCounts);
    }
    if (count == 4 && flag == nullptr) {
      yaml.fail(coefficients_line,
                "4 distortion coefficients and no distortion_model or fisheye_model key: these are cv::fisheye's k1 k2 k3 k4 "
                "or the radial-tangential k1 k2 p1 p2; say which with distortion_model: equidistant or plumb_bob");
    }
    return model;
  }
  if (count > most) {
    yaml.fail(coefficients_line, model.stated + " has at most " + std::to_string(most) + " coefficients, got " + std::to_string(count));
  }
  return model;
}

/// read_camera_model for a ROS CameraInfo or (`opencv`) an OpenCV YAML file. Without
/// accept_fisheye (read_camera_intrinsics) a fisheye file fails, naming read_camera_model.
inline CameraModel camera_from_yaml(const std::string& text, const std::string& path, bool opencv, int width, int height,
                                    bool accept_fisheye, double max_incidence_deg) {
  const CameraInfoYaml yaml =
      CameraInfoYaml::parse(text, "camera intrinsics file '" + path + (opencv ? "' (OpenCV YAML)" : "' (ROS CameraInfo YAML)"));

  // ROS fixes the key names; an OpenCV file has those its program chose: OpenCV's samples'
  // and the usual short ones.
  const YamlEntry* K_entry = opencv ? yaml.find_one_of({"camera_matrix", "cameraMatrix", "K"}) : yaml.find("camera_matrix");
  if (K_entry == nullptr) {
    yaml.fail(0, opencv ? "missing the camera matrix: no top-level key camera_matrix, cameraMatrix or K"
                        : "missing top-level key \"camera_matrix\"");  // e.g. only an indented one
  }
  int K_line = 0;
  const std::vector<double> k = yaml.matrix(*K_entry, K_line);
  if (k.size() != 9) yaml.fail(K_line, "\"" + K_entry->head.key + ".data\": expected the 9 numbers of K, got " + std::to_string(k.size()));
  Eigen::Matrix3d K;
  K << k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7], k[8];

  std::vector<double> coefficients;
  int coefficients_line = 0;
  const YamlEntry* D_entry =
      opencv ? yaml.find_one_of({"distortion_coefficients", "dist_coeffs", "distCoeffs", "D"}) : yaml.find("distortion_coefficients");
  if (D_entry != nullptr) coefficients = yaml.matrix(*D_entry, coefficients_line);
  const YamlDistortionModel model = yaml_distortion_model(yaml, opencv, coefficients, coefficients_line);
  if (model.fisheye && !accept_fisheye) {
    yaml.fail(model.line, model.stated +
                              ": the file describes a fisheye (equidistant, Kannala-Brandt) camera, and read_camera_intrinsics "
                              "reads pinhole cameras only; read it with read_camera_model");
  }
  const RadTanDistortion<double> distortion =
      model.fisheye ? RadTanDistortion<double>{} : intrinsics_distortion(coefficients, yaml.source(), coefficients_line);

  // 0 is CameraInfo's "not set"; a stated size must agree with the images.
  const YamlEntry* width_entry = yaml.find("image_width");
  const YamlEntry* height_entry = yaml.find("image_height");
  const int file_width = width_entry != nullptr ? yaml.integer(*width_entry) : 0;
  const int file_height = height_entry != nullptr ? yaml.integer(*height_entry) : 0;
  const int w = width > 0 ? width : file_width, h = height > 0 ? height : file_height;
  const bool width_differs = width > 0 && file_width > 0 && width != file_width;
  if (width_differs || (height > 0 && file_height > 0 && height != file_height)) {
    yaml.fail(width_differs ? width_entry->head.line : height_entry->head.line,
              "the file's image size " + intrinsics_size_text(file_width, file_height) +
                  " (image_width x image_height) differs from the images' size " + intrinsics_size_text(w, h));
  }
  if (w <= 0 || h <= 0) {
    yaml.fail(0, "image size unknown (" + intrinsics_size_text(w, h) +
                     "): the file has no non-zero image_width / image_height and no width / height was given");
  }
  if (!model.fisheye) return {CameraModel::Kind::pinhole, intrinsics_camera(K, w, h, distortion, yaml.source(), K_line), {}};

  intrinsics_check_K(K, "KannalaBrandtCamera", yaml.source(), K_line);
  KannalaBrandtCoefficients<double> c;
  double* const slots[] = {&c.k1, &c.k2, &c.k3, &c.k4};
  for (std::size_t i = 0; i < coefficients.size(); ++i) *slots[i] = coefficients[i];  // at most 4: checked above
  // The constructor refuses coefficients whose theta_d folds back inside the image (or
  // inside max_incidence_deg): the coefficients' line is the one at fault.
  const KannalaBrandtCamerad fisheye = intrinsics_construct(
      [&] { return KannalaBrandtCamerad(K(0, 0), K(1, 1), K(0, 2), K(1, 2), w, h, c, max_incidence_deg); }, yaml.source(),
      coefficients_line > 0 ? coefficients_line : K_line);
  return {CameraModel::Kind::fisheye, {}, fisheye};
}

/// read_camera_intrinsics for a plain-text file.
inline PinholeCamerad camera_from_message_number(const std::string& text, const std::string& path, int width, int height) {
  const std::string source = "camera intrinsics file '" + path + "' (plain text)";
  std::vector<double> numbers;
  std::vector<int> lines;  // line of each number
  for_each_line(text, [&](const std::string& line, int number) {
    const std::string content = line.substr(0, line.find('#'));
    std::size_t i = 0;
    while (i < content.size()) {
      i = content.find_first_not_of(" \t\r\v\f,", i);
      if (i == std::string::npos) break;
      const std::size_t token_end = std::min(content.size(), content.find_first_of(" \t\r\v\f,", i));
      const std::string token = content.substr(i, token_end - i);
      i = token_end;
      // The usual cause of a word here is a file in another format: say which are understood.
      numbers.push_back(intrinsics_number(token, source, number, "value " + std::to_string(numbers.size() + 1),
                                          " (expected OpenCalib JSON, ROS CameraInfo YAML with a camera_matrix key, OpenCV "
                                          "YAML, or plain numbers: K row-major, then k1 k2 p1 p2 [k3 ...])"));
      lines.push_back(number);
    }
  });
  if (numbers.size() < 9) {
    intrinsics_fail(source, 0, "has " + std::to_string(numbers.size()) +
                                   " numbers, expected the 9 of K (row-major 3x3) optionally followed by distortion coefficients");
  }
  const std::size_t count = numbers.size() - 9;
  if (!opencv_coefficient_count(count)) {
    intrinsics_fail(source, lines[9], std::to_string(count) + " distortion coefficients after K, " + kOpenCvCoefficientCounts);
  }
  const RadTanDistortion<double> distortion =
      intrinsics_distortion(std::vector<double>(numbers.begin() + 9, numbers.end()), source, count > 0 ? lines[9] : 0);
  if (width <= 0 || height <= 0) {
    intrinsics_fail(source, 0, "image size unknown (" + intrinsics_size_text(width, height) +
                                   "): a plain-text intrinsics file does not state it, pass the images' width and height");
  }
  Eigen::Matrix3d K;
  K << numbers[0], numbers[1], numbers[2], numbers[3], numbers[4], numbers[5], numbers[6], numbers[7], numbers[8];
  return intrinsics_camera(K, width, height, distortion, source, lines[0]);
}

/// read_camera_model and read_camera_intrinsics (`reader`, named in messages; it returns a
/// fisheye when accept_fisheye).
inline CameraModel read_camera_file(const char* reader, const std::string& path, int width, int height, bool accept_fisheye,
                                    double max_incidence_deg) {
  if (width < 0 || height < 0) {
    throw InvalidArgument(std::string(reader) + " '" + path + "': width and height must be >= 0 (0 = from the file), got " +
                          std::to_string(width) + "x" + std::to_string(height));
  }
  const std::string text = read_text_file(path, "camera intrinsics file");
  const std::size_t first = intrinsics_first_char(text);
  if (first < text.size() && text[first] == '{') return {CameraModel::Kind::pinhole, read_opencalib_intrinsics(path, width, height), {}};
  const bool opencv = is_opencv_yaml(text);
  if (opencv || has_camera_matrix_key(text)) return camera_from_yaml(text, path, opencv, width, height, accept_fisheye, max_incidence_deg);
  return {CameraModel::Kind::pinhole, camera_from_message_number(text, path, width, height), {}};
}

}  // namespace detail

/// Reads camera intrinsics from an OpenCalib JSON, an OpenCV YAML, a ROS CameraInfo YAML or
/// a plain-text file (see the top of this header; the format is chosen by content): the
/// fisheye when a YAML file's distortion_model is equidistant or fisheye (or an OpenCV
/// file's fisheye_model is 1), a pinhole camera otherwise.
///
/// `width` / `height` as for read_camera_intrinsics. `max_incidence_deg` is the fisheye's
/// largest imaged angle from the optical axis (KannalaBrandtCamera's parameter; 0: the
/// angle of the image's farthest corner), which no file states: a lens whose image circle
/// ends inside the image needs it, as its polynomial may fold back beyond the circle (a
/// FormatError says so). It is not used for a pinhole camera.
inline CameraModel read_camera_model(const std::string& path, int width = 0, int height = 0, double max_incidence_deg = 0) {
  if (!(max_incidence_deg >= 0 && max_incidence_deg < 180)) {
    throw InvalidArgument("read_camera_model '" + path + "': max_incidence_deg must be 0 (from the image) or in (0, 180), got " +
                          detail::message_number(max_incidence_deg));
  }
  return detail::read_camera_file("read_camera_model", path, width, height, true, max_incidence_deg);
}

/// Reads a pinhole camera as read_camera_model does; a fisheye file is a FormatError that
/// names read_camera_model.
///
/// `width` / `height` (> 0; 0 = from the file) are the images' size: they fill in a size
/// the file does not state (plain text always needs them) and must agree with a size a
/// YAML file states (FormatError naming both otherwise). For OpenCalib files they
/// override the stated size, as read_opencalib_intrinsics does (some of its samples state
/// the wrong height).
inline PinholeCamerad read_camera_intrinsics(const std::string& path, int width = 0, int height = 0) {
  return detail::read_camera_file("read_camera_intrinsics", path, width, height, false, 0).pinhole;
}

}  // namespace lcec
