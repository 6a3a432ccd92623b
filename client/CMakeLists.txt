# The `rescueplan` command-line client, in four libraries so each piece links only what it needs:
# - rescueplan_client_io (src/io/): map files (MovingAI, ROS YAML + PGM, text rows), manifests, path
#   files and cell arguments. Core and the manifest message only.
# - rescueplan_client_render: the mission drawing (render_mission), on the core only; used by the
#   `render --mission-json` / `simulate` commands and by the mission experiment's figure.
# - rescueplan_experiment (src/experiment/): the paper's experiments (the `experiment` subcommand),
#   in-process on the core; no gRPC.
# - rescueplan_client_lib: the other subcommands, the backends (remote over gRPC; --local runs
#   rescueplan_api's RPC bodies) and the reports. No server target is linked anywhere here.
# Headers are under include/rescueplan/client/ (io/, experiment/), sources under src/.
# main.cpp links the client and experiment libraries explicitly.
find_package(CLI11 CONFIG REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(yaml-cpp REQUIRED)

add_library(rescueplan_client_io STATIC
  src/io/cell_args.cpp
  src/io/manifest.cpp
  src/io/map_formats.cpp
  src/io/path_file.cpp
  src/io/pgm.cpp
  src/io/ros_yaml.cpp)
target_include_directories(rescueplan_client_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rescueplan_client_io PUBLIC rescueplan::core rescueplan::proto rescueplan::api
  PRIVATE yaml-cpp)

add_library(rescueplan_client_render STATIC
  src/render_mission.cpp)
target_include_directories(rescueplan_client_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rescueplan_client_render PUBLIC rescueplan::core)

add_library(rescueplan_experiment STATIC
  src/experiment/evaluation.cpp
  src/experiment/experiment_command.cpp
  src/experiment/markdown.cpp
  src/experiment/missions.cpp
  src/experiment/missions_report.cpp
  src/experiment/report.cpp
  src/experiment/scenarios.cpp
  src/experiment/suite.cpp
  src/experiment/tables.cpp)
target_include_directories(rescueplan_experiment PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rescueplan_experiment PUBLIC rescueplan_client_io
  rescueplan_client_render rescueplan::core CLI11::CLI11)

add_library(rescueplan_client_lib STATIC
  src/backend.cpp
  src/cli.cpp
  src/common.cpp
  src/evaluate_command.cpp
  src/health_command.cpp
  src/mission_backend.cpp
  src/mission_cli.cpp
  src/mission_commands.cpp
  src/plan_command.cpp
  src/plan_options.cpp
  src/render_command.cpp
  src/render_svg.cpp
  src/report.cpp
  src/reset_belief_command.cpp
  src/scen_command.cpp
  src/table.cpp
  src/upload_command.cpp)
target_include_directories(rescueplan_client_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rescueplan_client_lib PUBLIC rescueplan::api rescueplan_client_io
  rescueplan_client_render rescueplan::core rescueplan::proto gRPC::grpc++ CLI11::CLI11)

add_executable(rescueplan src/main.cpp)
target_link_libraries(rescueplan PRIVATE rescueplan_client_lib rescueplan_experiment)
# The version string comes from project(VERSION) in the top-level CMakeLists.txt, nowhere else.
target_compile_definitions(rescueplan_client_lib PRIVATE RESCUEPLAN_VERSION="${PROJECT_VERSION}")
