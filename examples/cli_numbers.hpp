#pragma once
// The command-line examples' number parsing (lcec-calibrate, lcec-online-stream): a value
// that is not wholly a finite number, or is out of range, is a UsageError naming the flag.

#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>

namespace lcec_examples {

/// A bad command line; the examples print it with "see --help" and exit with 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

inline double parse_double(const std::string& flag, const std::string& text) {
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::logic_error&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(value)) throw UsageError(flag + ": '" + text + "' is not a number");
  return value;
}

inline long long parse_integer(const std::string& flag, const std::string& text, long long lo, long long hi) {
  std::size_t used = 0;
  long long value = 0;
  try {
    value = std::stoll(text, &used);
  } catch (const std::logic_error&) {
    used = 0;
  }
  if (used == 0 || used != text.size()) throw UsageError(flag + ": '" + text + "' is not a whole number");
  if (value < lo || value > hi) {
    throw UsageError(flag + ": " + text + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return value;
}

}  // namespace lcec_examples
