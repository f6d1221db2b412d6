// Compiled, never run: every public header together under the strict flags a consumer may use
// (-Wconversion on top of lcec's own set), so that including lcec costs nobody a warning.
#include <lcec/io.hpp>
#include <lcec/lcec.hpp>
#include <lcec/sim/correspondences.hpp>
#include <lcec/sim/street.hpp>
#include <lcec/version.hpp>
