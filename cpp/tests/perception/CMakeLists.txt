# GoogleTest suites of the perception module.
sati_add_gtest(perception_test
  SOURCES synthetic_scene.cc
          organized_cloud_test.cc
          covariance_normals_test.cc
          oriented_box_test.cc
          plane_choice_test.cc
          table_detection_test.cc
          object_extraction_test.cc
          segmenter_test.cc
          point_view_test.cc
          real_data_test.cc
          plane_regions_test.cc
          voxel_clustering_test.cc
          sac_plane_model_test.cc
          sac_table_detection_test.cc
          convex_outline_test.cc
          organized_clustering_test.cc
  LIBS sati_perception)
# sac_plane_model_test.cc tests an internal class of src/perception.
target_include_directories(perception_test PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src/perception)
