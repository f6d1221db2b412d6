# libFuzzer harnesses, one per file reader; scripts/fuzz.sh builds and runs them.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(WARNING "LCEC_BUILD_FUZZERS: libFuzzer needs clang, the compiler is ${CMAKE_CXX_COMPILER_ID}; no fuzzers (configure with CXX=clang++)")
  return()
endif()
if(NOT LCEC_WITH_IO)
  message(WARNING "LCEC_BUILD_FUZZERS: the fuzzers exercise lcec::io's readers, which LCEC_WITH_IO=OFF leaves out; no fuzzers")
  return()
endif()

set(lcec_fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -g -O1)

# stb's decoders under the same sanitizers, for fuzz_image (Debian's libstb is not instrumented).
# Its own code is not held to lcec's warnings.
add_library(lcec_fuzz_stb OBJECT stb_impl.cpp)
target_include_directories(lcec_fuzz_stb PRIVATE ${Stb_INCLUDE_DIR})
target_compile_options(lcec_fuzz_stb PRIVATE ${lcec_fuzz_flags})

# lcec_add_fuzzer(name target...): tests/fuzz/<name>.cpp as a libFuzzer executable on the targets.
set(lcec_fuzzers "")
function(lcec_add_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_compile_options(${name} PRIVATE ${lcec_fuzz_flags})
  target_link_options(${name} PRIVATE ${lcec_fuzz_flags})
  lcec_target_warnings(${name})
  set(lcec_fuzzers ${lcec_fuzzers} ${name} PARENT_SCOPE)
endfunction()

foreach(name fuzz_pcd fuzz_lidar_bin fuzz_kitti fuzz_opencalib fuzz_nuscenes fuzz_sequence fuzz_camera_info)
  lcec_add_fuzzer(${name} lcec::io)
endforeach()
lcec_add_fuzzer(fuzz_image lcec::lcec lcec_fuzz_stb)
target_include_directories(fuzz_image SYSTEM PRIVATE ${Stb_INCLUDE_DIR})

# All of them and nothing else: cmake --build <build> --target lcec_fuzzers
add_custom_target(lcec_fuzzers DEPENDS ${lcec_fuzzers})

# Writes the committed seed corpora (see its first lines); built only when asked for.
add_executable(fuzz_make_corpus EXCLUDE_FROM_ALL make_corpus.cpp)
target_link_libraries(fuzz_make_corpus PRIVATE lcec::io)
lcec_target_warnings(fuzz_make_corpus)
