cmake_minimum_required(VERSION 3.21)
project(lcec VERSION 0.2.0 DESCRIPTION "Online target-free LiDAR-camera extrinsic calibration (EdO-LCEC)" LANGUAGES CXX)

option(LCEC_BUILD_TESTS "Build lcec's tests" ${PROJECT_IS_TOP_LEVEL})
option(LCEC_BUILD_EXAMPLES "Build lcec's examples" ${PROJECT_IS_TOP_LEVEL})
option(LCEC_BUILD_BENCHMARKS "Build lcec's benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(LCEC_WITH_IO "Provide lcec::io (image files through Debian's libstb-dev)" ON)
option(LCEC_WARNINGS_AS_ERRORS "Treat warnings in lcec's own targets as errors" OFF)
option(LCEC_INSTALL "Install lcec's headers, lcec::compiled and the CMake package" ${PROJECT_IS_TOP_LEVEL})
option(LCEC_BUILD_FUZZERS "Build the libFuzzer harnesses in tests/fuzz (needs clang)" OFF)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

# include/lcec/version.hpp states the same version as project() above.
file(STRINGS include/lcec/version.hpp lcec_version_lines REGEX "^#define LCEC_VERSION_(MAJOR|MINOR|PATCH) ")
string(REGEX REPLACE "[^;]*MAJOR ([0-9]+);[^;]*MINOR ([0-9]+);[^;]*PATCH ([0-9]+)" "\\1.\\2.\\3" lcec_header_version "${lcec_version_lines}")
if(NOT lcec_header_version VERSION_EQUAL PROJECT_VERSION)
  message(FATAL_ERROR "include/lcec/version.hpp says ${lcec_header_version}, project() says ${PROJECT_VERSION}")
endif()
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

if(NOT TARGET Eigen3::Eigen)
  find_package(Eigen3 3.4 REQUIRED NO_MODULE)  # reshaped(), Eigen 3.4's
endif()
if(NOT TARGET nanoflann::nanoflann)
  find_package(nanoflann 1.4 REQUIRED)  # 1.4 to 1.7: lcec/detail/nanoflann_compat.hpp switches on NANOFLANN_VERSION
endif()
find_package(Threads REQUIRED)  # stages run scenes and views on std::thread

# The core: header-only, Eigen + nanoflann only.
add_library(lcec INTERFACE)
add_library(lcec::lcec ALIAS lcec)
target_include_directories(lcec INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                          $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(lcec INTERFACE cxx_std_17)
target_link_libraries(lcec INTERFACE Eigen3::Eigen nanoflann::nanoflann Threads::Threads)
set(lcec_export_targets lcec)

include(cmake/lcecWarnings.cmake)

# lcec::compiled (opt-in): Calibrator<double> and Calibrator<float> on PinholeCamera, for any
# segmenter and depth estimator, compiled once. Linking it, a translation unit that calls
# solve() skips instantiating the pipeline (about a minute and 2 GB of compiler memory at
# -O2). Built when something links it, or when it is installed.
if(LCEC_INSTALL)
  set(lcec_compiled_exclude "")
else()
  set(lcec_compiled_exclude EXCLUDE_FROM_ALL)
endif()
set(lcec_compiled_sources "")
foreach(LCEC_SCALAR double float)
  configure_file(cmake/instantiate_calibrator.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/lcec_compiled/calibrator_${LCEC_SCALAR}.cpp @ONLY)
  list(APPEND lcec_compiled_sources ${CMAKE_CURRENT_BINARY_DIR}/lcec_compiled/calibrator_${LCEC_SCALAR}.cpp)
endforeach()
add_library(lcec_compiled STATIC ${lcec_compiled_exclude} ${lcec_compiled_sources})
add_library(lcec::compiled ALIAS lcec_compiled)
set_target_properties(lcec_compiled PROPERTIES EXPORT_NAME compiled POSITION_INDEPENDENT_CODE ON)
target_link_libraries(lcec_compiled PUBLIC lcec)
target_compile_definitions(lcec_compiled PUBLIC LCEC_COMPILED)
lcec_target_warnings(lcec_compiled)
list(APPEND lcec_export_targets lcec_compiled)

# lcec::io: file readers and image decoding; kept out of the core because of libstb.
if(LCEC_WITH_IO)
  if(NOT TARGET Stb::Stb)
    find_package(Stb REQUIRED)
  endif()
  add_library(lcec_io INTERFACE)
  add_library(lcec::io ALIAS lcec_io)
  set_target_properties(lcec_io PROPERTIES EXPORT_NAME io)
  target_link_libraries(lcec_io INTERFACE lcec Stb::Stb)
  list(APPEND lcec_export_targets lcec_io)
endif()

# API pages from the headers' /// comments: cmake --build <build> --target docs (needs
# Doxygen; writes <build>/docs/html/index.html).
if(PROJECT_IS_TOP_LEVEL)
  find_package(Doxygen QUIET)
  if(DOXYGEN_FOUND)
    set(DOXYGEN_PROJECT_NAME lcec)
    set(DOXYGEN_PROJECT_NUMBER ${PROJECT_VERSION})
    set(DOXYGEN_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/docs)
    set(DOXYGEN_USE_MDFILE_AS_MAINPAGE README.md)
    set(DOXYGEN_EXTRACT_ALL YES)
    set(DOXYGEN_EXCLUDE_SYMBOLS detail)
    set(DOXYGEN_EXCLUDE_PATTERNS */detail/*)
    set(DOXYGEN_STRIP_FROM_INC_PATH ${CMAKE_CURRENT_SOURCE_DIR}/include)
    set(DOXYGEN_GENERATE_LATEX NO)
    set(DOXYGEN_WARN_IF_UNDOCUMENTED NO)
    set(DOXYGEN_QUIET YES)
    doxygen_add_docs(docs include/lcec README.md ARCHITECTURE.md CHANGELOG.md WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
                     COMMENT "lcec API pages -> ${CMAKE_CURRENT_BINARY_DIR}/docs/html")
  endif()
endif()

if(LCEC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(LCEC_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()
if(LCEC_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(LCEC_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()

# Install + export so that find_package(lcec) works.
if(NOT LCEC_INSTALL)
  return()
endif()
install(TARGETS ${lcec_export_targets} EXPORT lcecTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(lcec_cmake_dir ${CMAKE_INSTALL_DATADIR}/lcec/cmake)
install(EXPORT lcecTargets NAMESPACE lcec:: DESTINATION ${lcec_cmake_dir})
configure_package_config_file(cmake/lcecConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/lcecConfig.cmake
                              INSTALL_DESTINATION ${lcec_cmake_dir})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/lcecConfigVersion.cmake COMPATIBILITY SameMinorVersion
                                 ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/lcecConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/lcecConfigVersion.cmake
              cmake/FindStb.cmake DESTINATION ${lcec_cmake_dir})
configure_file(cmake/lcec.pc.in ${CMAKE_CURRENT_BINARY_DIR}/lcec.pc @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/lcec.pc DESTINATION ${CMAKE_INSTALL_DATADIR}/pkgconfig)
install(FILES LICENSE README.md CHANGELOG.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
