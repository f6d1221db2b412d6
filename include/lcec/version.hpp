#pragma once
/// \file
/// lcec's version (semantic versioning; CMake's project() version must match, which the
/// top-level CMakeLists.txt checks at configure time).

#define LCEC_VERSION_MAJOR 0
#define LCEC_VERSION_MINOR 2
#define LCEC_VERSION_PATCH 0
/// One number for comparisons: 10000 * major + 100 * minor + patch.
#define LCEC_VERSION (LCEC_VERSION_MAJOR * 10000 + LCEC_VERSION_MINOR * 100 + LCEC_VERSION_PATCH)
#define LCEC_VERSION_STRING "0.2.0"
