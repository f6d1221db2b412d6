#pragma once
// Where the real-data tests find ../shared/data: LCEC_DATA_DIR, else the folder beside the
// checkout. Tests that need it are declared `TEST_CASE("..." * LCEC_REAL_DATA)` (their own
// ctest entry, <test>_real_data) and call `LCEC_REQUIRE_DATA(subdir)`, which skips the test
// case with a message when the folder is absent; the executable then exits with
// lcec::test::skip_exit_code, which ctest shows as "Skipped".

#include <cstdlib>
#include <doctest/doctest.h>
#include <string>
#include <sys/stat.h>

#include "test_skip.hpp"

namespace lcec::test {

inline std::string data_dir() {
  if (const char* env = std::getenv("LCEC_DATA_DIR"); env != nullptr && *env != '\0') return env;
  return LCEC_DEFAULT_DATA_DIR;
}

inline bool data_available(const std::string& subdir) {
  struct stat info {};
  const std::string path = data_dir() + "/" + subdir;
  return ::stat(path.c_str(), &info) == 0 && S_ISDIR(info.st_mode);
}

inline bool real_data_required() {
  const char* env = std::getenv("LCEC_REQUIRE_REAL_DATA");
  return env != nullptr && std::string(env) == "1";
}

}  // namespace lcec::test

/// The doctest suite of the test cases that need real data.
#define LCEC_REAL_DATA doctest::test_suite("real_data")

/// Skips the current test case (with a message saying where it looked) when the data
/// folder `subdir` is absent; evaluates to the folder's path otherwise.
/// With LCEC_REQUIRE_REAL_DATA=1 in the environment (CI sets it) a missing folder fails the
/// test instead, so that real-data tests cannot silently stop running.
#define LCEC_REQUIRE_DATA(subdir)                                                                           \
  const std::string data_path = ::lcec::test::data_dir() + "/" + (subdir);                                 \
  if (!::lcec::test::data_available(subdir)) {                                                              \
    if (::lcec::test::real_data_required()) FAIL("real data required but not found at " << data_path);    \
    MESSAGE("skipped: real data not found at " << data_path << " (set LCEC_DATA_DIR to ../shared/data)");   \
    ++::lcec::test::skipped_case_count();                                                                   \
    return;                                                                                                 \
  }
