# GoogleTest suites of the planning module.
sati_add_gtest(planning_test
  SOURCES robot_model_test.cc mesh_loader_test.cc collision_checker_test.cc
          collision_matrix_test.cc ik_solver_test.cc time_parametrization_test.cc
          blended_path_test.cc time_optimal_profile_test.cc
          motion_planner_test.cc cartesian_path_test.cc motion_bound_test.cc
          sphere_model_test.cc support_test.cc inner_spheres_test.cc free_states_test.cc
  LIBS sati_planning)
target_include_directories(planning_test PRIVATE ${PROJECT_SOURCE_DIR}/cpp/src/planning)
