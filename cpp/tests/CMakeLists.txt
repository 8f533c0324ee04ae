include(GoogleTest)

# One GoogleTest executable per module; each registers its cases with CTest.
function(sati_add_gtest name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    SATI_TEST_DATA_DIR="${SATI_TEST_DATA_DIR}"
    SATI_SHARED_DATA_DIR="${CMAKE_SOURCE_DIR}/../shared/data"
    SATI_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

sati_add_gtest(protocol_test
  SOURCES protocol/value_test.cc protocol/validator_test.cc protocol/schema_test.cc
          protocol/golden_test.cc
  LIBS sati_protocol)
sati_add_gtest(service_test
  SOURCES service/op_registry_test.cc
  LIBS sati_service)

add_subdirectory(perception)
add_subdirectory(planning)
