#pragma once
/// \file
/// Whole-file reads with errors that name the file (internal to lcec/io).

#include <cstdint>
#include <fstream>
#include <locale>
#include <sstream>
#include <string>
#include <string_view>
#include <sys/stat.h>
#include <vector>

#include "lcec/core/error.hpp"

namespace lcec::detail {

/// True when `path` names an existing regular file.
inline bool is_regular_file(const std::string& path) {
  struct stat info {};
  return ::stat(path.c_str(), &info) == 0 && S_ISREG(info.st_mode);
}

/// True when `path` names an existing directory.
inline bool is_directory(const std::string& path) {
  struct stat info {};
  return ::stat(path.c_str(), &info) == 0 && S_ISDIR(info.st_mode);
}

/// All bytes of a file. Throws IoError "<what> '<path>': <problem>" when it is missing,
/// a directory, or unreadable.
inline std::vector<std::uint8_t> read_file_bytes(const std::string& path, const std::string& what) {
  if (is_directory(path)) throw IoError(what + " '" + path + "': is a directory, expected a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IoError(what + " '" + path + "': cannot open (missing or unreadable)");
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw IoError(what + " '" + path + "': cannot determine its size");
  in.seekg(0, std::ios::beg);
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), size)) {
    throw IoError(what + " '" + path + "': read failed after " + std::to_string(in.gcount()) + " of " + std::to_string(size) + " bytes");
  }
  return bytes;
}

/// A number for a message: 12 significant digits without trailing zeros (2048, not
/// 2048.000000), independent of the global locale.
inline std::string message_number(double value) {
  std::ostringstream out;
  out.imbue(std::locale::classic());
  out.precision(12);
  out << value;
  return out.str();
}

/// 3 when `text` starts with a UTF-8 byte-order mark, else 0.
inline std::size_t utf8_bom_length(std::string_view text) { return text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0; }

/// Calls visit(line, number) for each '\n'-separated line of `text`, numbered from 1, after
/// a UTF-8 byte-order mark (the '\n' is not part of the line; a '\r' before it is).
template <class Visit>
void for_each_line(const std::string& text, Visit&& visit) {
  std::size_t start = utf8_bom_length(text);
  int number = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    visit(text.substr(start, end - start), ++number);
    start = end + 1;
  }
}

/// A file's content as text (see read_file_bytes for the errors).
inline std::string read_text_file(const std::string& path, const std::string& what) {
  const std::vector<std::uint8_t> bytes = read_file_bytes(path, what);
  return std::string(bytes.begin(), bytes.end());
}

}  // namespace lcec::detail
