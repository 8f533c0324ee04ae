add_library(sati_planning STATIC planning_placeholder.cc)
target_include_directories(sati_planning PUBLIC ${PROJECT_SOURCE_DIR}/cpp/include)
