# SATI: one top-level build. The core service (sati-core) and its tests live in cpp/.
cmake_minimum_required(VERSION 3.22)
# C is enabled on purpose: Debian's VTK (pulled in by PCL) references MPI::MPI_C, which
# find_package(MPI COMPONENTS C) can only define when the C language is on.
project(sati VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# Plain -O2: Debian's PCL is built without -march=native; mixing ISA flags breaks Eigen alignment.
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")

option(SATI_BUILD_TESTS "Build the GoogleTest suites" ON)

find_package(Threads REQUIRED)
find_package(MPI COMPONENTS C)
find_package(PCL 1.12 REQUIRED COMPONENTS common io features segmentation surface search kdtree filters)
find_package(ompl REQUIRED)
find_package(fcl REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(cppzmq REQUIRED)
# Debian ships msgpack-config.cmake under cmake/msgpackc-cxx/ (target msgpackc-cxx).
find_package(msgpackc-cxx REQUIRED CONFIG NAMES msgpack msgpackc-cxx)
find_package(nlohmann_json 3.9 REQUIRED)
find_package(urdfdom REQUIRED)
find_package(orocos_kdl REQUIRED)
find_package(assimp REQUIRED)
find_package(tinyxml2 REQUIRED)

set(SATI_PROTOCOL_DIR ${CMAKE_CURRENT_SOURCE_DIR}/python/sati/protocol)
set(SATI_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/tests)

if(SATI_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
endif()

add_subdirectory(cpp)
