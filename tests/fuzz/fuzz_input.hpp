#pragma once
// What every harness shares: lcec's readers take paths, so each input goes through a file,
// and an lcec::Error is the only way a reader may refuse it.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <system_error>

#include "lcec/core/error.hpp"

namespace lcec::fuzz {

/// This process's scratch folder, created on first use and removed at exit. One per process
/// because libFuzzer's -jobs and -fork run several at once.
inline const std::filesystem::path& scratch_folder() {
  struct Folder {
    std::filesystem::path path = std::filesystem::temp_directory_path() / ("lcec-fuzz-" + std::to_string(::getpid()));
    Folder() { std::filesystem::create_directories(path); }
    ~Folder() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  static const Folder folder;
  return folder.path;
}

/// The path of scratch file `name`, with no file there. Each input goes to a new file because
/// ext4 writes a file that is truncated and rewritten through to the disk on close
/// (auto_da_alloc), which made the runs ten times slower.
inline std::string fresh_scratch_path(const std::string& name) {
  const std::filesystem::path path = scratch_folder() / name;
  std::error_code ec;
  std::filesystem::remove(path, ec);
  return path.string();
}

/// Writes `size` bytes to the scratch file `name` and returns its path. Aborts when the write
/// fails: a harness that fed the readers a missing file would fuzz nothing but the IoError.
inline std::string write_scratch(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const std::string path = fresh_scratch_path(name);
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  out.close();
  if (!out) std::abort();
  return path;
}

/// Runs `read`, taking an lcec::Error as the reader refusing bad input. Any other exception
/// leaves the harness, which aborts and libFuzzer reports it: lcec promises only lcec::Error.
template <class Read>
void read_or_refuse(Read&& read) {
  try {
    read();
  } catch (const Error&) {
  }
}

}  // namespace lcec::fuzz
