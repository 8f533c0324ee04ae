# sati_planning: robot model (urdfdom + SRDF), FCL collision checking, IK (Eigen damped least
# squares), OMPL RRTConnect planning, Cartesian paths and time parametrization.
find_package(Qhull CONFIG REQUIRED)
add_library(sati_planning STATIC
  status.cc
  srdf.cc
  robot_model.cc
  scene.cc
  allowed_collisions.cc
  collision_matrix.cc
  ik_solver.cc
  blended_path.cc
  time_optimal_profile.cc
  rest_to_rest_profile.cc
  corner_blends.cc
  time_parametrization.cc
  cartesian_path.cc
  fcl/mesh_loader.cc
  fcl/convex_hull.cc
  motion_bound.cc
  sphere_model.cc
  inner_spheres.cc
  shape_distance.cc
  support.cc
  fcl/collision_checker.cc
  ompl/path_mending.cc
  ompl/motion_planner.cc)
target_include_directories(sati_planning PUBLIC ${PROJECT_SOURCE_DIR}/cpp/include)
target_include_directories(sati_planning PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
  ${OMPL_INCLUDE_DIRS} ${urdfdom_INCLUDE_DIRS})
target_link_libraries(sati_planning
  PUBLIC Eigen3::Eigen
  PRIVATE ${OMPL_LIBRARIES} fcl ${urdfdom_LIBRARIES} assimp::assimp tinyxml2::tinyxml2 Qhull::qhull_r
          nlohmann_json::nlohmann_json)
