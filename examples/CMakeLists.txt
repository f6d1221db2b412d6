# lcec_add_example(name source target): an example executable on `target` (lcec::lcec or
# lcec::io) that finds ../shared/data by default.
function(lcec_add_example name source target)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${target})
  target_compile_definitions(${name} PRIVATE LCEC_DEFAULT_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
  lcec_target_warnings(${name})
endfunction()

lcec_add_example(lcec_pose_stage pose_stage.cpp lcec::lcec)
lcec_add_example(lcec_custom_segmenter custom_segmenter.cpp lcec::compiled)
lcec_add_example(lcec_pointcloud2 pointcloud2.cpp lcec::compiled)
if(LCEC_WITH_IO)
  lcec_add_example(lcec_kitti_overlay kitti_overlay.cpp lcec::io)
  lcec_add_example(lcec_render_views render_views.cpp lcec::io)
  lcec_add_example(lcec_dpcm_kitti dpcm_kitti.cpp lcec::io)
  lcec_add_example(lcec_align_edges align_edges.cpp lcec::io)
  # The main job from a shell, installed under its command name.
  lcec_add_example(lcec_calibrate calibrate.cpp lcec::io)
  target_link_libraries(lcec_calibrate PRIVATE lcec::compiled)
  set_target_properties(lcec_calibrate PROPERTIES OUTPUT_NAME lcec-calibrate)
  install(TARGETS lcec_calibrate RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  # OnlineCalibrator in a host's loop: a drive pushed as a stream at its frame rate.
  lcec_add_example(lcec_online_stream online_stream.cpp lcec::io)
  target_link_libraries(lcec_online_stream PRIVATE lcec::compiled)
  set_target_properties(lcec_online_stream PROPERTIES OUTPUT_NAME lcec-online-stream)
endif()
