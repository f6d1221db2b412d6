if(NOT TARGET doctest::doctest)
  find_package(doctest REQUIRED)
endif()

# One doctest main shared by the test executables.
add_library(lcec_doctest_main OBJECT doctest_main.cpp)
target_link_libraries(lcec_doctest_main PUBLIC doctest::doctest)

file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tmp)

# lcec_add_test(name target): tests/<name>.cpp as an executable on `target` (lcec::lcec or
# lcec::io), registered with ctest under `name`.
function(lcec_add_test name target)
  add_executable(${name} ${name}.cpp $<TARGET_OBJECTS:lcec_doctest_main>)
  target_link_libraries(${name} PRIVATE ${target} doctest::doctest)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE LCEC_DEFAULT_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
                                             LCEC_TEST_TMP_DIR="${CMAKE_CURRENT_BINARY_DIR}/tmp")
  lcec_target_warnings(${name})
  add_test(NAME ${name} COMMAND ${name})
endfunction()

foreach(name test_se3 test_metrics test_camera test_image test_point_traits test_robust_cost test_gauss_newton test_p3p test_pnp)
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

if(LCEC_WITH_IO)
  lcec_add_test(test_projection_kitti lcec::io)
  lcec_add_test(test_lidar_edges lcec::io)
  foreach(name test_io_kitti test_io_lidar_bin test_io_pcd test_io_json test_io_image test_overlay)
    lcec_add_test(${name} lcec::io)
  endforeach()
endif()

add_subdirectory(packaging)
lcec_add_test(test_graph_segmenter lcec::lcec)
lcec_add_test(test_concepts lcec::lcec)
lcec_add_test(test_mask lcec::lcec)
