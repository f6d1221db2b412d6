# Benchmarks print accuracy and time together; with OpenCV / Ceres installed they also run
# the peer on the same data and print the ratio. They are never run by ctest.
find_package(OpenCV QUIET COMPONENTS core calib3d imgproc)
find_package(Ceres QUIET)

# lcec_add_benchmark(name [USES_IO | NEEDS_IO]): benchmarks/<name>.cpp on lcec::lcec, with
# OpenCV / Ceres when found. USES_IO links lcec::io when it is built and then defines
# LCEC_BENCH_HAVE_IO and LCEC_DEFAULT_DATA_DIR (../shared/data); NEEDS_IO builds the benchmark
# only then.
function(lcec_add_benchmark name)
  cmake_parse_arguments(ARG "USES_IO;NEEDS_IO" "" "" ${ARGN})
  if(ARG_NEEDS_IO AND NOT LCEC_WITH_IO)
    return()
  endif()
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE lcec::lcec)
  lcec_target_warnings(${name})
  if((ARG_USES_IO OR ARG_NEEDS_IO) AND LCEC_WITH_IO)
    target_link_libraries(${name} PRIVATE lcec::io)
    target_compile_definitions(${name} PRIVATE LCEC_BENCH_HAVE_IO LCEC_DEFAULT_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
  endif()
  if(OpenCV_FOUND)
    target_link_libraries(${name} PRIVATE ${OpenCV_LIBS})
    target_include_directories(${name} SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
    target_compile_definitions(${name} PRIVATE LCEC_HAVE_OPENCV)
  endif()
  if(Ceres_FOUND)
    target_link_libraries(${name} PRIVATE Ceres::ceres)
    target_compile_definitions(${name} PRIVATE LCEC_HAVE_CERES)
  endif()
endfunction()

message(STATUS "lcec benchmarks: OpenCV ${OpenCV_FOUND}, Ceres ${Ceres_FOUND}")
lcec_add_benchmark(bench_pose)
lcec_add_benchmark(bench_segmentation USES_IO)
lcec_add_benchmark(bench_projection USES_IO)
lcec_add_benchmark(bench_matching)
lcec_add_benchmark(bench_alignment_edges USES_IO)
lcec_add_benchmark(bench_dpcm NEEDS_IO)
lcec_add_benchmark(bench_edge_alignment NEEDS_IO)
lcec_add_benchmark(bench_sim)
lcec_add_benchmark(bench_calibrator USES_IO)
target_link_libraries(bench_calibrator PRIVATE lcec::compiled)
lcec_add_benchmark(bench_monitor USES_IO)
