// The doctest main of every test executable: doctest's own, except that a run in which a
// case skipped itself (real data missing, tests/test_data.hpp) and none failed exits with
// skip_exit_code, so that ctest reports the entry as skipped instead of passed.
#define DOCTEST_CONFIG_IMPLEMENT
#include <doctest/doctest.h>

#include <cstdio>

#include "test_skip.hpp"

int main(int argc, char** argv) {
  doctest::Context context(argc, argv);
  const int result = context.run();
  if (context.shouldExit() || result != 0) return result;
  const int skipped = lcec::test::skipped_case_count();
  if (skipped == 0) return 0;
  std::printf("lcec: %d test case%s skipped, real data not found (see the messages above)\n", skipped, skipped == 1 ? "" : "s");
  return lcec::test::skip_exit_code;
}
