add_library(sati_perception STATIC perception_placeholder.cc)
target_include_directories(sati_perception PUBLIC ${PROJECT_SOURCE_DIR}/cpp/include)
