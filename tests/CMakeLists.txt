if(NOT TARGET doctest::doctest)
  find_package(doctest REQUIRED)
endif()

# One doctest main shared by the test executables.
add_library(lcec_doctest_main OBJECT doctest_main.cpp)
target_link_libraries(lcec_doctest_main PUBLIC doctest::doctest)

file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)

# A test executable exits with 77 when a case skipped itself (real data missing,
# test_skip.hpp): ctest shows the entry as skipped and counts it in its summary.
set(lcec_skip_exit_code 77)

# lcec_add_test(name target [ARGS...]): tests/<name>.cpp as an executable on `target`
# (lcec::lcec or lcec::io), registered with ctest under `name` (run with ARGS). Without
# ARGS, its real-data cases (the doctest suite "real_data", test_data.hpp) are an entry of
# their own, <name>_real_data, so that a skip there does not hide the other cases' result.
function(lcec_add_test name target)
  add_executable(${name} ${name}.cpp $<TARGET_OBJECTS:lcec_doctest_main>)
  target_link_libraries(${name} PRIVATE ${target} doctest::doctest)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE LCEC_DEFAULT_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
                                             LCEC_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  lcec_target_warnings(${name})
  file(READ ${name}.cpp source)
  string(REGEX MATCHALL "\nTEST_CASE\\(" all_cases "${source}")
  string(REGEX MATCHALL "\nTEST_CASE\\([^\n]*LCEC_REAL_DATA\\)" real_data_cases "${source}")
  list(LENGTH all_cases case_count)
  list(LENGTH real_data_cases real_data_count)
  if(ARGN OR real_data_count EQUAL 0)
    lcec_add_test_entry(${name} ${name} ${ARGN})
  else()
    if(real_data_count LESS case_count)
      lcec_add_test_entry(${name} ${name} --test-suite-exclude=real_data)
    endif()
    lcec_add_test_entry(${name}_real_data ${name} --test-suite=real_data)
  endif()
endfunction()

# lcec_add_test_entry(entry executable [ARGS...]): one ctest entry running `executable`.
function(lcec_add_test_entry entry executable)
  add_test(NAME ${entry} COMMAND ${executable} ${ARGN})
  set_tests_properties(${entry} PROPERTIES SKIP_RETURN_CODE ${lcec_skip_exit_code})
endfunction()

foreach(name test_se3 test_symmetric_eigen test_metrics test_camera test_image test_point_traits test_robust_cost test_gauss_newton test_p3p test_pnp test_fisheye)
  lcec_add_test(${name} lcec::lcec)
endforeach()

lcec_add_test(test_random lcec::lcec)
lcec_add_test(test_parallel lcec::lcec)
lcec_add_test(test_ransac lcec::lcec)
lcec_add_test(test_pnp_ransac lcec::lcec)
lcec_add_test(test_multi_scene lcec::lcec)
lcec_add_test(test_projection lcec::lcec)
lcec_add_test(test_contour lcec::lcec)
lcec_add_test(test_corners lcec::lcec)
lcec_add_test(test_layout lcec::lcec)
lcec_add_test(test_feature_density lcec::lcec)
lcec_add_test(test_scene_discriminator lcec::lcec)
lcec_add_test(test_mutual_minimum lcec::lcec)
lcec_add_test(test_similarity2d lcec::lcec)
lcec_add_test(test_edge_alignment lcec::lcec)
lcec_add_test(test_image_edges lcec::lcec)
lcec_add_test(test_distance_transform lcec::lcec)
lcec_add_test(test_corner_matching lcec::lcec)
lcec_add_test(test_dpcm lcec::lcec)
lcec_add_test(test_mask_matching lcec::lcec)
lcec_add_test(test_sim lcec::lcec)
# The Calibrator comes ready-made from lcec::compiled (instantiating it costs a TU over a
# minute); its KITTI case joins the same executable when lcec::io is there.
if(LCEC_WITH_IO)
  # Its KITTI and float cases are ctest entries of their own, so that ctest -j runs them in
  # parallel with the rest.
  lcec_add_test(test_calibrator lcec::io --test-case-exclude=*KITTI*,*float*)
  target_link_libraries(test_calibrator PRIVATE lcec::compiled)
  target_compile_definitions(test_calibrator PRIVATE LCEC_TEST_HAVE_IO=1)
  lcec_add_test_entry(test_calibrator_kitti test_calibrator --test-case=*KITTI*)
  lcec_add_test_entry(test_calibrator_float test_calibrator --test-case=*float*)
else()
  lcec_add_test(test_calibrator lcec::lcec)
  target_link_libraries(test_calibrator PRIVATE lcec::compiled)
endif()
lcec_add_test(test_prior lcec::lcec)
lcec_add_test(test_quality lcec::lcec)
lcec_add_test(test_online lcec::lcec)
target_link_libraries(test_online PRIVATE lcec::compiled)

if(LCEC_WITH_IO)
  lcec_add_test(test_projection_kitti lcec::io)
  lcec_add_test(test_lidar_edges lcec::io)
  foreach(name test_io_kitti test_io_lidar_bin test_io_pcd test_io_json test_io_image test_io_sequence test_overlay)
    lcec_add_test(${name} lcec::io)
  endforeach()
endif()

# Compiled, never run: all public headers under -Wconversion as well (tests/header_check.cpp).
if(LCEC_WITH_IO)
  add_library(lcec_header_check OBJECT header_check.cpp)
  target_link_libraries(lcec_header_check PRIVATE lcec::io)
  lcec_target_warnings(lcec_header_check)
  if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
    target_compile_options(lcec_header_check PRIVATE -Wconversion)
  endif()
endif()

add_subdirectory(packaging)
lcec_add_test(test_graph_segmenter lcec::lcec)
lcec_add_test(test_concepts lcec::lcec)
lcec_add_test(test_mask lcec::lcec)

# lcec-calibrate's exit codes and messages on bad input, the monitor's two verdicts and a focal length 5 % off.
if(LCEC_WITH_IO AND LCEC_BUILD_EXAMPLES)
  # lcec_add_cli_test(name code regex [REQUIRE_PATH real-data-file] args...)
  function(lcec_add_cli_test name code regex)
    cmake_parse_arguments(PARSE_ARGV 3 cli "" "REQUIRE_PATH" "")
    string(REPLACE ";" "|" arguments "${cli_UNPARSED_ARGUMENTS}")
    add_test(NAME ${name} COMMAND ${CMAKE_COMMAND} "-DCOMMAND=$<TARGET_FILE:lcec_calibrate>|${arguments}" -DEXPECT_CODE=${code}
                                  "-DEXPECT_REGEX=${regex}" "-DREQUIRE_PATH=${cli_REQUIRE_PATH}" -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/check_command.cmake)
    set_tests_properties(${name} PROPERTIES SKIP_REGULAR_EXPRESSION "lcec-test-skipped:")
  endfunction()
  lcec_add_cli_test(cli_unknown_flag 2 "unknown flag '--bogus'.*see --help" --bogus)
  lcec_add_cli_test(cli_missing_input 1 "/nonexistent" --kitti-raw /nonexistent)
  lcec_add_cli_test(cli_bad_frames 2 "--frames.*see --help" --kitti-raw /nonexistent --frames 5:x)
  lcec_add_cli_test(cli_two_sources 2 "two sources: --kitti-raw and --kitti360" --kitti-raw a --kitti360 b)
  lcec_add_cli_test(cli_unknown_segmenter 2 "--segmenter: 'sam' is not one of: graph" --segmenter sam)
  lcec_add_cli_test(cli_bad_initial 2 "--initial: expected 16 numbers.*got 3" --initial "1 2 3")
  lcec_add_cli_test(cli_missing_value 2 "--threads needs a value" --threads)
  lcec_add_cli_test(cli_output_is_file 2 "--output: .*is an existing file" --output ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.txt)
  lcec_add_cli_test(cli_help 0 "usage: lcec-calibrate" --help)
  lcec_add_cli_test(cli_empty_frames 2 "--frames: '5:2' selects no frame" --kitti-raw /nonexistent --frames 5:2)
  lcec_add_cli_test(cli_huge_initial_error 2 "--initial-error: expected \"deg m\" with 0 <= deg <= 180" --initial-error "1e308 1e308")
  # The README's demo end to end: success and within 0.1 deg / 0.02 m (measured 0.076 deg / 0.0118 m).
  lcec_add_cli_test(cli_demo_success 0 "status: success.*e_r 0\\.0[0-9]+ deg .*e_t 0\\.0[01][0-9]+ m" --quiet --output ${CMAKE_CURRENT_BINARY_DIR}/tmp/demo)
  # The monitor at the synthetic truth, and 1 deg / 10 cm off it (4 scenes: ~10 s each).
  lcec_add_cli_test(cli_check_calibrated 0 "check: calibrated after 4 frames" --check --scenes 4 --quiet --output ${CMAKE_CURRENT_BINARY_DIR}/tmp/check)
  lcec_add_cli_test(cli_check_drifted 3 "check: drifted after 4 frames" --check --scenes 4 --initial-error "1 0.1" --seed 3 --quiet
                    --output ${CMAKE_CURRENT_BINARY_DIR}/tmp/check)
  # A focal length 5 % long: the pose it settles on looks consistent across the 10 scenes; the
  # intrinsics check must say unreliable (exit 3).
  lcec_add_cli_test(cli_wrong_focal_unreliable 3 "status: unreliable.*the intrinsics or the pose are wrong" --scenes 10 --focal-scale 1.05 --quiet
                    --output ${CMAKE_CURRENT_BINARY_DIR}/tmp/focal)
  lcec_add_cli_test(cli_bad_prior 2 "--prior: expected two numbers > 0" --prior "0 1")
  lcec_add_cli_test(cli_prior_one_number 2 "--prior: expected two numbers > 0" --prior "5")
  lcec_add_cli_test(cli_bad_rig 2 "--rig: must be kitti, vehicle, side, rear or fisheye" --rig boat)
  lcec_add_cli_test(cli_bad_lidar 2 "--lidar: must be spinning or livox" --lidar mems)
  lcec_add_cli_test(cli_livox_with_beams 2 "--beams applies only to --lidar spinning" --lidar livox --beams 32)
  lcec_add_cli_test(cli_bad_scan 2 "--scan: must be spinning, sparse or non-repetitive" --scan rosette)
  lcec_add_cli_test(cli_bad_sweep_spacing 2 "--sweep-spacing: expected one number" --sweeps 2 --sweep-spacing -1)
  # The monitor through the fisheye's pinhole view (6 scenes: at 4 its window is still wide).
  lcec_add_cli_test(cli_fisheye_check_calibrated 0 "check: calibrated after 6 frames" --rig fisheye --scenes 6 --check --quiet
                    --output ${CMAKE_CURRENT_BINARY_DIR}/tmp/fisheye_check)
  lcec_add_cli_test(cli_fisheye_check_drifted 3 "check: drifted after 6 frames" --rig fisheye --scenes 6 --check --initial-error "1 0.1" --seed 3
                    --quiet --output ${CMAKE_CURRENT_BINARY_DIR}/tmp/fisheye_check_drifted)
  lcec_add_cli_test(cli_lens_fov_without_sequence 2 "--lens-fov applies only to --sequence" --lens-fov 190)
  lcec_add_cli_test(cli_bad_view_fov 1 "PinholeViewOptions::max_fov_deg must be in" --rig fisheye --scenes 1 --view-fov 175)
  lcec_add_cli_test(cli_camera_without_nuscenes 2 "--camera applies only to --nuscenes" --camera CAM_FRONT)
  lcec_add_cli_test(cli_missing_nuscenes 1 "/nonexistent" --nuscenes /nonexistent)
  lcec_add_cli_test(cli_sequence_needs_intrinsics 2 "--sequence needs --intrinsics" --sequence list.txt)
  lcec_add_cli_test(cli_sequence_missing_list 1 "sequence list '/nonexistent/list.txt': cannot open" --sequence /nonexistent/list.txt
                    --intrinsics /nonexistent/camera.yaml)
  # Your own frames: the PJLab frame through a --sequence list (written here, since the data's
  # folder is the machine's), read with the monitor at its ground truth (one frame: no decision yet).
  # Without the data it shows as skipped (check_command.cmake's REQUIRE_PATH).
  set(pjlab ${PROJECT_SOURCE_DIR}/../shared/data/pjlab_opencalib/scene_auto)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/tmp/sequence/pjlab.txt "# cloud image\n${pjlab}/calib.pcd ${pjlab}/calib.png\n")
  lcec_add_cli_test(cli_sequence_pjlab 3 "frame 0 \\(calib\\): offset .*check: not_enough_evidence after 1 frames" REQUIRE_PATH ${pjlab}/calib.pcd
                    --check --quiet
                    --sequence ${CMAKE_CURRENT_BINARY_DIR}/tmp/sequence/pjlab.txt --intrinsics ${pjlab}/center_camera-intrinsic.json
                    --extrinsics ${pjlab}/top_center_lidar-to-center_camera-extrinsic.json --output ${CMAKE_CURRENT_BINARY_DIR}/tmp/sequence_out)
endif()
