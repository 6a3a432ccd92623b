# rescueplan_core: the planner library. Pure C++20; no gRPC, protobuf or spdlog. The build type
# decides the optimisation flags (Release: CMake's -O3 -DNDEBUG).
add_library(rescueplan_core STATIC
  src/allocator.cpp
  src/astar.cpp
  src/belief.cpp
  src/cell_text.cpp
  src/distance_field.cpp
  src/exact.cpp
  src/fused_astar.cpp
  src/goal_fields.cpp
  src/grid.cpp
  src/hypotheses.cpp
  src/sample_clustering.cpp
  src/map_set.cpp
  src/metrics.cpp
  src/mission.cpp
  src/mission_plan.cpp
  src/movingai.cpp
  src/options.cpp
  src/posterior.cpp
  src/prior_model.cpp
  src/repair.cpp
  src/status.cpp
  src/stop.cpp
  src/strategies.cpp
)
add_library(rescueplan::core ALIAS rescueplan_core)
target_include_directories(rescueplan_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Eigen (header-only) for the posterior's component tables (posterior.cpp); private: no public
# core header includes it.
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
target_link_libraries(rescueplan_core PRIVATE Eigen3::Eigen)
