#pragma once
// How a test executable tells ctest that some of its cases skipped themselves.

namespace lcec::test {

/// Exit code of a test run in which no case failed and at least one was skipped (ctest's
/// SKIP_RETURN_CODE for every entry, tests/CMakeLists.txt).
constexpr int skip_exit_code = 77;

/// Test cases of this run that skipped themselves (read by tests/doctest_main.cpp).
inline int& skipped_case_count() {
  static int count = 0;
  return count;
}

}  // namespace lcec::test
