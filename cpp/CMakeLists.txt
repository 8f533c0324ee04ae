# The core: protocol (schema, codec, validation), service (socket loop, op table), the
# perception and planning modules, and the sati-core binary.

# --- the one protocol schema, embedded into the binary at build time ---------------------
file(GLOB SATI_SCHEMA_FILES CONFIGURE_DEPENDS
  ${SATI_PROTOCOL_DIR}/protocol.json ${SATI_PROTOCOL_DIR}/ops/*.json)
set(SATI_SCHEMA_CC ${CMAKE_CURRENT_BINARY_DIR}/generated/schema_embed.cc)
add_custom_command(
  OUTPUT ${SATI_SCHEMA_CC}
  COMMAND ${CMAKE_COMMAND} -DOUT=${SATI_SCHEMA_CC} -DDIR=${SATI_PROTOCOL_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_schema.cmake
  DEPENDS ${SATI_SCHEMA_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_schema.cmake
  COMMENT "Embedding the protocol schema")

add_library(sati_protocol STATIC
  src/protocol/value.cc
  src/protocol/view.cc
  src/protocol/schema.cc
  src/protocol/validator.cc
  src/protocol/envelope.cc
  ${SATI_SCHEMA_CC})
target_include_directories(sati_protocol PUBLIC include)
target_link_libraries(sati_protocol PUBLIC msgpackc-cxx nlohmann_json::nlohmann_json)
target_compile_definitions(sati_protocol PUBLIC MSGPACK_NO_BOOST)

add_subdirectory(src/perception)
add_subdirectory(src/planning)

# The one source that uses pcl/surface (ConvexHull) compiles PCL's templates itself, so that
# sati-core never needs libpcl_surface, which links VTK: the docker image links with
# -Wl,--as-needed and ships no VTK (docs/docker.md). Only this file: elsewhere the
# precompiled instantiations keep the build quick.
set_source_files_properties(src/perception/table_detection.cc DIRECTORY src/perception
  PROPERTIES COMPILE_DEFINITIONS PCL_NO_PRECOMPILE)

add_library(sati_service STATIC
  src/service/log.cc
  src/service/op_registry.cc
  src/service/server.cc
  src/service/service_ops.cc
  src/service/perception_ops.cc
  src/service/planning_ops.cc
  src/service/all_ops.cc)
target_include_directories(sati_service PUBLIC include)
target_link_libraries(sati_service PUBLIC sati_protocol sati_perception sati_planning cppzmq Threads::Threads)
target_compile_definitions(sati_service PUBLIC SATI_CORE_VERSION="${PROJECT_VERSION}")

add_executable(sati-core apps/sati_core_main.cc)
target_link_libraries(sati-core PRIVATE sati_service)

# The benchmark floor: a bare ZeroMQ echo with no protocol layer.
add_executable(sati-bare-echo apps/bare_echo_main.cc)
target_link_libraries(sati-bare-echo PRIVATE cppzmq)

if(SATI_BUILD_TESTS)
  add_subdirectory(tests)
endif()
