#pragma once
/// \file
/// PCD v0.7 point clouds (the Point Cloud Library's format): read_pcd and write_pcd.
///
/// A PCD file is a text header (`VERSION FIELDS SIZE TYPE COUNT WIDTH HEIGHT VIEWPOINT
/// POINTS DATA`, one per line, `#` comments allowed) followed by the points:
///  - `DATA ascii`: one point per line, the values of all fields separated by spaces;
///  - `DATA binary`: point records back to back, each the fields in header order;
///  - `DATA binary_compressed`: uint32 compressed_size, uint32 uncompressed_size, then an
///    LZF stream (lcec/io/detail/lzf.hpp) of compressed_size bytes that expands to the
///    fields stored column by column: all points' x, then all y, ..., each field's COUNT
///    elements together per point.
/// Binary values are little-endian. Fields have a TYPE (F float, I signed, U unsigned), a
/// SIZE in bytes (F: 4, 8; I/U: 1, 2, 4, 8) and a COUNT of elements (the first is used).
///
/// Every failure throws an lcec::Error subclass whose message starts with
/// "PCD file '<path>': ": IoError when the file is missing, unreadable or shorter than its
/// header says, FormatError when it is malformed.

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <locale>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "lcec/core/error.hpp"
#include "lcec/core/point_traits.hpp"
#include "lcec/io/detail/file.hpp"
#include "lcec/io/detail/json.hpp"  // parse_double: locale-independent number parsing
#include "lcec/io/detail/lzf.hpp"

namespace lcec {

/// How write_pcd() stores the points: the value of the PCD `DATA` line.
enum class PcdEncoding { ascii, binary, binary_compressed };

namespace detail {

/// One entry of a PCD header's FIELDS line.
struct PcdField {
  std::string name;
  std::size_t size = 4;    ///< bytes per element: 1, 2, 4 or 8
  char type = 'F';         ///< 'F' floating point, 'I' signed or 'U' unsigned integer
  std::size_t count = 1;   ///< elements per point
  std::size_t offset = 0;  ///< bytes from the start of a point record to this field
};

/// A parsed and checked PCD header.
struct PcdHeader {
  std::vector<PcdField> fields;
  std::uint64_t width = 0;
  std::uint64_t height = 1;
  std::uint64_t points = 0;
  PcdEncoding encoding = PcdEncoding::ascii;
  std::size_t point_size = 0;   ///< bytes of one point record: sum of size * count
  std::size_t data_offset = 0;  ///< first byte after the DATA line
  std::size_t data_line = 0;    ///< 1-based line number of the DATA line

  /// Index into `fields` of the field called `name`, or -1.
  int field_index(std::string_view name) const noexcept {
    for (std::size_t i = 0; i < fields.size(); ++i) {
      if (fields[i].name == name) return static_cast<int>(i);
    }
    return -1;
  }
};

[[noreturn]] inline void pcd_format_error(const std::string& path, const std::string& problem) {
  throw FormatError("PCD file '" + path + "': " + problem);
}

[[noreturn]] inline void pcd_io_error(const std::string& path, const std::string& problem) {
  throw IoError("PCD file '" + path + "': " + problem);
}

/// Up to 60 characters of `text` with unprintable bytes shown as '?', for messages.
inline std::string printable_excerpt(std::string_view text) {
  std::string out;
  for (const char c : text.substr(0, 60)) out += (static_cast<unsigned char>(c) >= 0x20 && static_cast<unsigned char>(c) < 0x7f) ? c : '?';
  if (text.size() > 60) out += "...";
  return out;
}

/// Splits a line at spaces, tabs and carriage returns.
inline void split_whitespace(std::string_view line, std::vector<std::string_view>& tokens) {
  tokens.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) tokens.push_back(line.substr(start, i - start));
  }
}

/// The line starting at `pos` (without its newline); moves `pos` past it.
inline std::string_view next_line(const std::vector<std::uint8_t>& bytes, std::size_t& pos) {
  const char* begin = reinterpret_cast<const char*>(bytes.data()) + pos;
  const void* newline = std::memchr(begin, '\n', bytes.size() - pos);
  const std::size_t length = newline == nullptr ? bytes.size() - pos : static_cast<std::size_t>(static_cast<const char*>(newline) - begin);
  pos += newline == nullptr ? length : length + 1;
  return {begin, length};
}

inline bool parse_uint64(std::string_view token, std::uint64_t& value) noexcept {
  const char* last = token.data() + token.size();
  const std::from_chars_result result = std::from_chars(token.data(), last, value);
  return result.ec == std::errc() && result.ptr == last && !token.empty();
}

/// `v` as the float lcec stores; a finite value beyond float's range is a FormatError naming
/// `where` and `index` ("line 12", "point 7"). NaN and infinities pass: organised clouds mark
/// missing returns with them.
inline float pcd_float(double v, const std::string& path, const char* where, std::size_t index) {
  // The doubles that round to a finite float: below FLT_MAX + half its ulp (2^103).
  constexpr double kFloatLimit = static_cast<double>(std::numeric_limits<float>::max()) + 0x1p103;
  if (std::isfinite(v) && !(std::abs(v) < kFloatLimit)) {
    char number[32];
    std::snprintf(number, sizeof number, "%.9g", v);
    pcd_format_error(path, std::string(where) + " " + std::to_string(index) + ": value " + number + " is outside the float range");
  }
  return static_cast<float>(v);
}

/// Reads the header of a PCD file held in `bytes` and checks it (see read_pcd()).
inline PcdHeader parse_pcd_header(const std::vector<std::uint8_t>& bytes, const std::string& path) {
  PcdHeader header;
  std::vector<std::string_view> tokens;
  std::vector<std::string> names, types;
  std::vector<std::uint64_t> sizes, counts;
  bool have_fields = false, have_size = false, have_type = false, have_count = false;
  bool have_width = false, have_height = false, have_points = false, have_version = false;
  std::size_t pos = 0;
  std::size_t line_number = 0;

  const auto numbers = [&](std::string_view key, std::vector<std::uint64_t>& out) {
    out.clear();
    for (std::size_t i = 1; i < tokens.size(); ++i) {
      std::uint64_t v = 0;
      if (!parse_uint64(tokens[i], v)) {
        pcd_format_error(path, std::string(key) + " entry '" + printable_excerpt(tokens[i]) + "' is not a non-negative integer (line " +
                                   std::to_string(line_number) + ")");
      }
      out.push_back(v);
    }
  };
  const auto single = [&](std::string_view key) {
    std::vector<std::uint64_t> v;
    numbers(key, v);
    if (v.size() != 1) pcd_format_error(path, std::string(key) + " needs exactly one value (line " + std::to_string(line_number) + ")");
    return v.front();
  };
  const auto once = [&](bool& seen, std::string_view key) {
    if (seen) pcd_format_error(path, "header repeats " + std::string(key) + " (line " + std::to_string(line_number) + ")");
    seen = true;
  };

  for (;;) {
    if (pos >= bytes.size()) pcd_format_error(path, "the header ends without a DATA line (not a PCD file?)");
    const std::string_view line = next_line(bytes, pos);
    ++line_number;
    split_whitespace(line, tokens);
    if (tokens.empty() || tokens.front().front() == '#') continue;
    const std::string_view key = tokens.front();
    if (key == "VERSION") {
      once(have_version, key);
    } else if (key == "FIELDS") {
      once(have_fields, key);
      for (std::size_t i = 1; i < tokens.size(); ++i) names.emplace_back(tokens[i]);
      if (names.empty()) pcd_format_error(path, "FIELDS lists no field");
    } else if (key == "SIZE") {
      once(have_size, key);
      numbers(key, sizes);
    } else if (key == "TYPE") {
      once(have_type, key);
      for (std::size_t i = 1; i < tokens.size(); ++i) types.emplace_back(tokens[i]);
    } else if (key == "COUNT") {
      once(have_count, key);
      numbers(key, counts);
    } else if (key == "WIDTH") {
      once(have_width, key);
      header.width = single(key);
    } else if (key == "HEIGHT") {
      once(have_height, key);
      header.height = single(key);
    } else if (key == "POINTS") {
      once(have_points, key);
      header.points = single(key);
    } else if (key == "VIEWPOINT") {
      // The sensor pose; lcec returns points in the file's frame and ignores it.
    } else if (key == "DATA") {
      if (tokens.size() != 2) pcd_format_error(path, "DATA needs one value: ascii, binary or binary_compressed");
      if (tokens[1] == "ascii") {
        header.encoding = PcdEncoding::ascii;
      } else if (tokens[1] == "binary") {
        header.encoding = PcdEncoding::binary;
      } else if (tokens[1] == "binary_compressed") {
        header.encoding = PcdEncoding::binary_compressed;
      } else {
        pcd_format_error(path, "unknown DATA '" + printable_excerpt(tokens[1]) + "', expected ascii, binary or binary_compressed");
      }
      break;
    } else {
      pcd_format_error(path, "unknown header line '" + printable_excerpt(line) + "' (line " + std::to_string(line_number) +
                                 "; not a PCD v0.7 file?)");
    }
  }
  header.data_offset = pos;
  header.data_line = line_number;

  if (!have_fields) pcd_format_error(path, "the header has no FIELDS line");
  if (!have_size) pcd_format_error(path, "the header has no SIZE line");
  if (!have_type) pcd_format_error(path, "the header has no TYPE line");
  if (!have_width) pcd_format_error(path, "the header has no WIDTH line");
  if (!have_count) counts.assign(names.size(), 1);
  const auto check_length = [&](std::size_t n, const char* key) {
    if (n != names.size()) {
      pcd_format_error(path, std::string(key) + " has " + std::to_string(n) + " entries but FIELDS has " + std::to_string(names.size()));
    }
  };
  check_length(sizes.size(), "SIZE");
  check_length(types.size(), "TYPE");
  check_length(counts.size(), "COUNT");

  std::uint64_t offset = 0;
  for (std::size_t i = 0; i < names.size(); ++i) {
    PcdField field;
    field.name = names[i];
    const std::string& type = types[i];
    const std::uint64_t size = sizes[i];
    const bool valid_type = type == "F" || type == "I" || type == "U";
    const bool valid_size = type == "F" ? (size == 4 || size == 8) : (size == 1 || size == 2 || size == 4 || size == 8);
    if (!valid_type || !valid_size) {
      pcd_format_error(path, "field '" + field.name + "' has unsupported TYPE " + printable_excerpt(type) + " with SIZE " +
                                 std::to_string(size) + " (supported: F 4/8, I and U 1/2/4/8)");
    }
    if (counts[i] == 0 || counts[i] > (std::uint64_t{1} << 20)) {
      pcd_format_error(path, "field '" + field.name + "' has COUNT " + std::to_string(counts[i]) + " (expected 1 to 1048576)");
    }
    if ((field.name == "x" || field.name == "y" || field.name == "z" || field.name == "intensity") && header.field_index(field.name) >= 0) {
      pcd_format_error(path, "FIELDS lists '" + field.name + "' twice");
    }
    field.type = type.front();
    field.size = static_cast<std::size_t>(size);
    field.count = static_cast<std::size_t>(counts[i]);
    field.offset = static_cast<std::size_t>(offset);
    offset += size * counts[i];
    header.fields.push_back(field);
  }
  if (offset > (std::uint64_t{1} << 31)) pcd_format_error(path, "a point record of " + std::to_string(offset) + " bytes is too large");
  header.point_size = static_cast<std::size_t>(offset);

  for (const char* required : {"x", "y", "z"}) {
    if (header.field_index(required) < 0) {
      std::string list;
      for (const std::string& name : names) list += (list.empty() ? "" : " ") + name;
      pcd_format_error(path, std::string("the header has no '") + required + "' field (FIELDS " + list + "); x, y and z are required");
    }
  }

  if (header.height != 0 && header.width > std::numeric_limits<std::uint64_t>::max() / header.height) {
    pcd_format_error(path, "WIDTH*HEIGHT overflows");
  }
  const std::uint64_t width_height = header.width * header.height;
  if (!have_points) header.points = width_height;
  if (header.points != width_height) {
    pcd_format_error(path, "POINTS " + std::to_string(header.points) + " disagrees with WIDTH*HEIGHT = " + std::to_string(header.width) +
                               "*" + std::to_string(header.height) + " = " + std::to_string(width_height));
  }
  return header;
}

/// One little-endian value of a PCD field element at `p`, converted to double.
inline double pcd_value(const std::uint8_t* p, char type, std::size_t size) noexcept {
  std::uint64_t bits = 0;
  for (std::size_t k = 0; k < size; ++k) bits |= std::uint64_t{p[k]} << (8 * k);
  if (type == 'F') {
    if (size == 4) {
      const auto bits32 = static_cast<std::uint32_t>(bits);
      float f = 0;
      std::memcpy(&f, &bits32, sizeof f);
      return static_cast<double>(f);
    }
    double d = 0;
    std::memcpy(&d, &bits, sizeof d);
    return d;
  }
  if (type == 'U') return static_cast<double>(bits);
  if (size < 8) {
    const std::uint64_t sign = std::uint64_t{1} << (8 * size - 1);
    bits = (bits ^ sign) - sign;  // sign-extend to 64 bits
  }
  return static_cast<double>(static_cast<std::int64_t>(bits));
}

/// Appends the shortest text that reads back as exactly `value` ("C" locale).
inline void append_float(std::string& out, float value) {
#if defined(__cpp_lib_to_chars) && __cpp_lib_to_chars >= 201611L
  char buffer[48];
  const std::to_chars_result result = std::to_chars(buffer, buffer + sizeof buffer, value);
  out.append(buffer, result.ptr);
#else
  std::ostringstream stream;
  stream.imbue(std::locale::classic());
  stream.precision(std::numeric_limits<float>::max_digits10);
  stream << value;
  out += stream.str();
#endif
}

inline void append_le(std::string& out, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) out += static_cast<char>((v >> (8 * k)) & 0xffu);
}

inline void append_le(std::string& out, float value) {
  std::uint32_t bits = 0;
  std::memcpy(&bits, &value, sizeof bits);
  append_le(out, bits);
}

}  // namespace detail

/// Reads a PCD v0.7 file (`DATA ascii`, `binary` or `binary_compressed`).
///
/// Fields `x y z` (metres, in the sensor frame the file was written in) are required;
/// `intensity` is optional (0 when absent); any other field is skipped. Every SIZE/TYPE
/// combination (F 4/8, I and U 1/2/4/8) is read and converted to float; for a field with
/// COUNT > 1 its first element is used. The VIEWPOINT is ignored. Non-finite values
/// (organised clouds mark missing returns with NaN) are returned as they are. Bytes after
/// the last point (or after the compressed block) are ignored: some writers pad files.
///
/// Throws IoError when the file is missing or unreadable or holds fewer points than
/// POINTS (too few data lines or bytes), FormatError for a malformed header (no x/y/z,
/// POINTS != WIDTH*HEIGHT, unknown DATA, ...), a non-numeric or mis-sized data line, or a
/// corrupt LZF block. Every message names the file.
inline std::vector<PointXYZI> read_pcd(const std::string& path) {
  const std::vector<std::uint8_t> bytes = detail::read_file_bytes(path, "PCD file");
  const detail::PcdHeader header = detail::parse_pcd_header(bytes, path);
  const int ix = header.field_index("x"), iy = header.field_index("y"), iz = header.field_index("z");
  const int ii = header.field_index("intensity");
  const std::size_t available = bytes.size() - header.data_offset;
  std::vector<PointXYZI> cloud;

  if (header.encoding == PcdEncoding::ascii) {
    // Token index of the first element of each field on a data line.
    std::vector<std::size_t> first_token(header.fields.size());
    std::size_t tokens_per_line = 0;
    for (std::size_t f = 0; f < header.fields.size(); ++f) {
      first_token[f] = tokens_per_line;
      tokens_per_line += header.fields[f].count;
    }
    // A data line holds each value and a separator: refuse a header whose COUNTs ask for
    // more values per line than the data has bytes before allocating for them.
    if (header.points > 0 && tokens_per_line > available / 2 + 1) {
      detail::pcd_format_error(path, "the header's COUNTs make " + std::to_string(tokens_per_line) + " values per point, but the data has only " +
                                         std::to_string(available) + " bytes");
    }
    cloud.reserve(static_cast<std::size_t>(std::min<std::uint64_t>(header.points, available / (2 * tokens_per_line) + 1)));
    std::vector<std::string_view> tokens;
    std::vector<double> values(tokens_per_line);
    std::size_t pos = header.data_offset;
    std::size_t line_number = header.data_line;
    while (pos < bytes.size()) {
      const std::string_view line = detail::next_line(bytes, pos);
      ++line_number;
      detail::split_whitespace(line, tokens);
      if (tokens.empty()) continue;
      if (cloud.size() == header.points) {
        detail::pcd_format_error(path, "more data lines than POINTS = " + std::to_string(header.points) + " (line " +
                                           std::to_string(line_number) + ")");
      }
      if (tokens.size() != tokens_per_line) {
        detail::pcd_format_error(path, "line " + std::to_string(line_number) + " has " + std::to_string(tokens.size()) +
                                           " values, expected " + std::to_string(tokens_per_line));
      }
      for (std::size_t t = 0; t < tokens.size(); ++t) {
        std::string_view token = tokens[t];
        if (token.size() > 1 && token.front() == '+' && token[1] != '-' && token[1] != '+') token.remove_prefix(1);
        if (!detail::parse_double(token, values[t])) {
          detail::pcd_format_error(path, "line " + std::to_string(line_number) + ": '" + detail::printable_excerpt(tokens[t]) +
                                             "' is not a number");
        }
      }
      const auto value = [&](int field) {
        return detail::pcd_float(values[first_token[static_cast<std::size_t>(field)]], path, "line", line_number);
      };
      PointXYZI p;
      p.x = value(ix);
      p.y = value(iy);
      p.z = value(iz);
      if (ii >= 0) p.intensity = value(ii);
      cloud.push_back(p);
    }
    if (cloud.size() != header.points) {
      detail::pcd_io_error(path, "truncated: POINTS is " + std::to_string(header.points) + " but the data has only " +
                                     std::to_string(cloud.size()) + " lines");
    }
    return cloud;
  }

  if (header.points > std::numeric_limits<std::uint64_t>::max() / header.point_size) {
    detail::pcd_format_error(path, "POINTS " + std::to_string(header.points) + " times the point size overflows");
  }
  const std::uint64_t data_size_64 = header.points * header.point_size;

  const std::uint8_t* data = bytes.data() + header.data_offset;
  std::vector<std::uint8_t> decompressed;
  bool columns = false;  // binary: point records; binary_compressed: one column per field
  if (header.encoding == PcdEncoding::binary) {
    if (header.points > available / header.point_size) {
      detail::pcd_io_error(path, "truncated: DATA binary needs " + std::to_string(data_size_64) + " bytes for POINTS " +
                                     std::to_string(header.points) + " but the file has " + std::to_string(available) +
                                     " after the header");
    }
  } else {
    if (available < 8) {
      if (header.points == 0 && available == 0) return cloud;
      detail::pcd_io_error(path, "truncated: DATA binary_compressed needs 8 bytes of sizes, the file has " + std::to_string(available) +
                                     " after the header");
    }
    std::uint32_t compressed_size = 0, uncompressed_size = 0;
    for (int k = 0; k < 4; ++k) {
      compressed_size |= std::uint32_t{data[k]} << (8 * k);
      uncompressed_size |= std::uint32_t{data[4 + k]} << (8 * k);
    }
    if (compressed_size > available - 8) {
      detail::pcd_io_error(path, "truncated: compressed_size is " + std::to_string(compressed_size) + " bytes but only " +
                                     std::to_string(available - 8) + " follow");
    }
    if (uncompressed_size != data_size_64) {
      detail::pcd_format_error(path, "uncompressed_size " + std::to_string(uncompressed_size) + " disagrees with POINTS " +
                                         std::to_string(header.points) + " * point size " + std::to_string(header.point_size) +
                                         " = " + std::to_string(data_size_64));
    }
    if (uncompressed_size > detail::lzf_max_decompressed_size(compressed_size)) {
      detail::pcd_format_error(path, "corrupt LZF block: " + std::to_string(compressed_size) + " compressed bytes cannot expand to " +
                                         std::to_string(uncompressed_size));
    }
    decompressed = detail::lzf_decompress(data + 8, compressed_size, uncompressed_size, "PCD file '" + path + "'");
    data = decompressed.data();
    columns = true;
  }

  const auto n = static_cast<std::size_t>(header.points);
  if (n == 0) return cloud;
  const auto field_base = [&](int f) {
    const detail::PcdField& field = header.fields[static_cast<std::size_t>(f)];
    return columns ? data + n * field.offset : data + field.offset;
  };
  const auto stride = [&](int f) {
    const detail::PcdField& field = header.fields[static_cast<std::size_t>(f)];
    return columns ? field.size * field.count : header.point_size;
  };
  const std::uint8_t* base[4] = {field_base(ix), field_base(iy), field_base(iz), ii >= 0 ? field_base(ii) : nullptr};
  const std::size_t step[4] = {stride(ix), stride(iy), stride(iz), ii >= 0 ? stride(ii) : 0};
  const detail::PcdField* used[4] = {&header.fields[static_cast<std::size_t>(ix)], &header.fields[static_cast<std::size_t>(iy)],
                                      &header.fields[static_cast<std::size_t>(iz)],
                                      ii >= 0 ? &header.fields[static_cast<std::size_t>(ii)] : nullptr};
  cloud.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto value = [&](int k) {
      const double v = detail::pcd_value(base[k] + i * step[k], used[k]->type, used[k]->size);
      return detail::pcd_float(v, path, "point", i);
    };
    PointXYZI& p = cloud[i];
    p.x = value(0);
    p.y = value(1);
    p.z = value(2);
    if (ii >= 0) p.intensity = value(3);
  }
  return cloud;
}

/// Writes `cloud` (any range of points lcec can read, see point_traits.hpp) as a PCD v0.7
/// file with fields `x y z intensity`, all F 4 (float), WIDTH = POINTS = the number of
/// points, HEIGHT 1, identity VIEWPOINT. `ascii` writes the shortest decimal text that
/// reads back as the same float; `binary` and `binary_compressed` store the bytes exactly.
/// Throws IoError when the file cannot be written, InvalidArgument when a compressed cloud
/// would exceed the format's 4 GiB block.
template <class Cloud>
void write_pcd(const std::string& path, const Cloud& cloud, PcdEncoding encoding) {
  using Point = cloud_point_t<Cloud>;
  check_point_type<Point>();
  const auto n = static_cast<std::size_t>(std::distance(std::begin(cloud), std::end(cloud)));

  std::string out = "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\n"
                    "COUNT 1 1 1 1\nWIDTH " +
                    std::to_string(n) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(n) + "\nDATA ";
  const auto values = [](const Point& p) {
    const Eigen::Vector3f xyz = point_xyz<float>(p);
    return std::array<float, 4>{xyz.x(), xyz.y(), xyz.z(), point_intensity<float>(p)};
  };

  if (encoding != PcdEncoding::ascii && encoding != PcdEncoding::binary && encoding != PcdEncoding::binary_compressed) {
    throw InvalidArgument("write_pcd '" + path + "': unknown PcdEncoding " + std::to_string(static_cast<int>(encoding)));
  }
  switch (encoding) {
    case PcdEncoding::ascii: {
      out += "ascii\n";
      out.reserve(out.size() + n * 40);
      for (const Point& p : cloud) {
        const std::array<float, 4> v = values(p);
        for (int k = 0; k < 4; ++k) {
          detail::append_float(out, v[static_cast<std::size_t>(k)]);
          out += k == 3 ? '\n' : ' ';
        }
      }
      break;
    }
    case PcdEncoding::binary: {
      out += "binary\n";
      out.reserve(out.size() + n * 16);
      for (const Point& p : cloud) {
        for (const float v : values(p)) detail::append_le(out, v);
      }
      break;
    }
    case PcdEncoding::binary_compressed: {
      out += "binary_compressed\n";
      if (n > std::numeric_limits<std::uint32_t>::max() / 16) {
        throw InvalidArgument("write_pcd '" + path + "': " + std::to_string(n) + " points exceed binary_compressed's 4 GiB limit");
      }
      std::vector<std::uint8_t> column_major(n * 16);
      std::size_t i = 0;
      for (const Point& p : cloud) {
        const std::array<float, 4> v = values(p);
        for (std::size_t k = 0; k < 4; ++k) std::memcpy(column_major.data() + (k * n + i) * 4, &v[k], 4);
        ++i;
      }
#if defined(__BYTE_ORDER__) && defined(__ORDER_BIG_ENDIAN__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
      for (std::size_t b = 0; b < column_major.size(); b += 4) std::reverse(column_major.begin() + b, column_major.begin() + b + 4);
#endif
      const std::vector<std::uint8_t> compressed = detail::lzf_compress(column_major.data(), column_major.size());
      if (compressed.size() > std::numeric_limits<std::uint32_t>::max()) {
        throw InvalidArgument("write_pcd '" + path + "': the compressed block exceeds binary_compressed's 4 GiB limit");
      }
      detail::append_le(out, static_cast<std::uint32_t>(compressed.size()));
      detail::append_le(out, static_cast<std::uint32_t>(column_major.size()));
      out.append(reinterpret_cast<const char*>(compressed.data()), compressed.size());
      break;
    }
  }

  std::ofstream file(path, std::ios::binary | std::ios::trunc);
  if (!file) throw IoError("PCD file '" + path + "': cannot open for writing");
  file.write(out.data(), static_cast<std::streamsize>(out.size()));
  file.close();
  if (!file) throw IoError("PCD file '" + path + "': write failed");
}

}  // namespace lcec
