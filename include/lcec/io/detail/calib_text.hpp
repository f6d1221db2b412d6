#pragma once
/// \file
/// A parser for the "key: numbers..." calibration text files of the KITTI family
/// (internal to lcec/io).
///
/// Accepted syntax, one entry a line:
///
///   key: v1 v2 v3 ...      # whitespace-separated values after the first ':'
///   v1 v2 v3 ...           # a line without a key (KITTI-360's calib_cam_to_velo.txt)
///
/// A key is the non-empty text before the first ':' with no whitespace in it; a line whose
/// text before ':' has whitespace counts as a keyless line. Blank lines and lines starting
/// with '#' are skipped; "\r\n" line ends are accepted. Values stay as text until they are
/// asked for, so entries that are not numbers ("calib_time: 09-Jan-2012 13:57:47") do not get
/// in the way of the ones that are. Numbers are parsed locale-independently and must be
/// finite.
///
/// Errors: a missing or unreadable file is an IoError; a missing key, a wrong count, a token
/// that is not a number or a key given twice is a FormatError. Every message names the file
/// (and, where there is one, the line).

#include <Eigen/Core>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <map>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "lcec/core/error.hpp"
#include "lcec/io/detail/file.hpp"

namespace lcec::detail {

/// The parsed content of one calibration text file.
class CalibText {
 public:
  /// Reads and parses `path`. `what` names the kind of file in error messages
  /// ("KITTI raw camera calibration"). Throws IoError when the file is missing or unreadable.
  static CalibText read(const std::string& path, const std::string& what) {
    return parse(read_text_file(path, what), what + " '" + path + "'");
  }

  /// Parses `text`; `source` names it in error messages (e.g. "calibration file 'a.txt'").
  static CalibText parse(const std::string& text, const std::string& source) {
    CalibText result;
    result.source_ = source;
    for_each_line(text, [&result](const std::string& line, int number) { result.add_line(line, number); });
    return result;
  }

  /// The file (or text) this was parsed from, as used in error messages.
  const std::string& source() const noexcept { return source_; }

  /// True when the file has an entry `key`.
  bool has(const std::string& key) const { return entries_.count(key) != 0; }

  /// The values of `key` as numbers. Throws FormatError when the key is missing, given more
  /// than once, or has a value that is not a finite number.
  std::vector<double> numbers(const std::string& key) const {
    const Entry& entry = find(key);
    return to_numbers(entry.tokens, "key \"" + key + "\" (line " + std::to_string(entry.line) + ")");
  }

  /// As numbers(key), also requiring exactly `expected` values.
  std::vector<double> numbers(const std::string& key, std::size_t expected) const {
    std::vector<double> values = numbers(key);
    if (values.size() != expected) {
      throw FormatError(source_ + ": key \"" + key + "\" (line " + std::to_string(find(key).line) + ") has " +
                        std::to_string(values.size()) + " numbers where " + std::to_string(expected) + " are expected");
    }
    return values;
  }

  /// The values of `key` as a Rows x Cols matrix stored row-major in the file (the KITTI
  /// convention: "P_rect_02: p00 p01 p02 p03 p10 ..."). Errors as numbers(key, Rows * Cols).
  template <int Rows, int Cols>
  Eigen::Matrix<double, Rows, Cols> matrix(const std::string& key) const {
    static_assert(Rows > 0 && Cols > 0, "lcec: CalibText::matrix needs fixed, positive sizes");
    const std::vector<double> values = numbers(key, static_cast<std::size_t>(Rows) * static_cast<std::size_t>(Cols));
    Eigen::Matrix<double, Rows, Cols> M;
    for (int r = 0; r < Rows; ++r) {
      for (int c = 0; c < Cols; ++c) M(r, c) = values[static_cast<std::size_t>(r * Cols + c)];
    }
    return M;
  }

  /// All values on lines without a key, in file order, as numbers. Throws FormatError when
  /// there are none or one is not a finite number.
  std::vector<double> keyless_numbers() const {
    if (keyless_.empty()) throw FormatError(source_ + ": no line of bare numbers (without a \"key:\") found");
    std::vector<double> values;
    for (const Entry& entry : keyless_) {
      const std::vector<double> line_values = to_numbers(entry.tokens, "line " + std::to_string(entry.line));
      values.insert(values.end(), line_values.begin(), line_values.end());
    }
    return values;
  }

  /// As keyless_numbers(), also requiring exactly `expected` values.
  std::vector<double> keyless_numbers(std::size_t expected) const {
    std::vector<double> values = keyless_numbers();
    if (values.size() != expected) {
      throw FormatError(source_ + ": has " + std::to_string(values.size()) + " bare numbers where " + std::to_string(expected) +
                        " are expected");
    }
    return values;
  }

  /// As keyless_numbers(Rows * Cols), arranged row-major.
  template <int Rows, int Cols>
  Eigen::Matrix<double, Rows, Cols> keyless_matrix() const {
    static_assert(Rows > 0 && Cols > 0, "lcec: CalibText::keyless_matrix needs fixed, positive sizes");
    const std::vector<double> values = keyless_numbers(static_cast<std::size_t>(Rows) * static_cast<std::size_t>(Cols));
    Eigen::Matrix<double, Rows, Cols> M;
    for (int r = 0; r < Rows; ++r) {
      for (int c = 0; c < Cols; ++c) M(r, c) = values[static_cast<std::size_t>(r * Cols + c)];
    }
    return M;
  }

  /// The keys in the file, sorted.
  std::vector<std::string> keys() const {
    std::vector<std::string> result;
    result.reserve(entries_.size());
    for (const auto& key_entry : entries_) result.push_back(key_entry.first);
    return result;
  }

 private:
  struct Entry {
    std::vector<std::string> tokens;
    int line = 0;
    int duplicate_line = 0;  // line of a second occurrence of the key; 0: none
  };

  static bool is_space(char c) noexcept { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

  static std::vector<std::string> split(const std::string& text) {
    std::vector<std::string> tokens;
    std::size_t i = 0;
    while (i < text.size()) {
      while (i < text.size() && is_space(text[i])) ++i;
      const std::size_t start = i;
      while (i < text.size() && !is_space(text[i])) ++i;
      if (i > start) tokens.push_back(text.substr(start, i - start));
    }
    return tokens;
  }

  void add_line(const std::string& line, int line_number) {
    std::size_t first = 0;
    while (first < line.size() && is_space(line[first])) ++first;
    if (first == line.size() || line[first] == '#') return;

    const std::size_t colon = line.find(':', first);
    if (colon != std::string::npos && colon > first) {
      const std::string key = line.substr(first, colon - first);
      bool has_space = false;
      for (char c : key) has_space = has_space || is_space(c);
      if (!has_space) {
        Entry entry;
        entry.tokens = split(line.substr(colon + 1));
        entry.line = line_number;
        const auto inserted = entries_.emplace(key, std::move(entry));
        if (!inserted.second && inserted.first->second.duplicate_line == 0) inserted.first->second.duplicate_line = line_number;
        return;
      }
    }
    Entry entry;
    entry.tokens = split(line);
    entry.line = line_number;
    keyless_.push_back(std::move(entry));
  }

  const Entry& find(const std::string& key) const {
    const auto it = entries_.find(key);
    if (it == entries_.end()) throw FormatError(source_ + ": missing key \"" + key + "\"");
    if (it->second.duplicate_line != 0) {
      throw FormatError(source_ + ": key \"" + key + "\" is given twice (lines " + std::to_string(it->second.line) + " and " +
                        std::to_string(it->second.duplicate_line) + ")");
    }
    return it->second;
  }

  // `where` names the entry in messages ("key \"R\" (line 2)").
  std::vector<double> to_numbers(const std::vector<std::string>& tokens, const std::string& where) const {
    std::vector<double> values;
    values.reserve(tokens.size());
    for (std::size_t i = 0; i < tokens.size(); ++i) {
      const std::string& token = tokens[i];
      // from_chars is locale-independent but, unlike strtod, refuses a leading '+'.
      const char* begin = token.data();
      const char* end = token.data() + token.size();
      if (begin != end && *begin == '+' && end - begin > 1 && begin[1] != '-' && begin[1] != '+') ++begin;
      double value = 0;
      const std::from_chars_result parsed = std::from_chars(begin, end, value);
      if (parsed.ec == std::errc::result_out_of_range) {
        throw FormatError(source_ + ": " + where + ": value " + std::to_string(i + 1) + " '" + token + "' is out of the double range");
      }
      if (parsed.ec != std::errc() || parsed.ptr != end) {
        throw FormatError(source_ + ": " + where + ": value " + std::to_string(i + 1) + " '" + token + "' is not a number");
      }
      if (!std::isfinite(value)) {
        throw FormatError(source_ + ": " + where + ": value " + std::to_string(i + 1) + " '" + token + "' is not a finite number");
      }
      values.push_back(value);
    }
    return values;
  }

  std::string source_;
  std::map<std::string, Entry> entries_;
  std::vector<Entry> keyless_;
};

}  // namespace lcec::detail
