# sati_perception: table, objects and oriented boxes from one organized cloud (PCL).
add_library(sati_perception STATIC
  segment_params.cc
  organized_cloud.cc
  up_prior.cc
  covariance_normals.cc
  covariance_normals_avx2.cc
  convex_outline.cc
  plane_choice.cc
  plane_regions.cc
  table_detection.cc
  sac_plane_model.cc
  sac_table_detection.cc
  height_band.cc
  organized_clustering.cc
  voxel_clustering.cc
  object_extraction.cc
  oriented_box.cc
  segmenter.cc)
target_include_directories(sati_perception PUBLIC ${PROJECT_SOURCE_DIR}/cpp/include)
target_include_directories(sati_perception SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_compile_definitions(sati_perception PUBLIC ${PCL_DEFINITIONS})
target_link_libraries(sati_perception PUBLIC ${PCL_LIBRARIES} Eigen3::Eigen)
