# The `rescueplan` command-line client, in four libraries so each piece links only what it needs:
# - rescueplan_client_io (io/): map files (MovingAI, ROS YAML + PGM, text rows), manifests, path
#   files and cell arguments. Core and the manifest message only.
# - rescueplan_client_render: the mission drawing (render_mission), on the core only; used by the
#   `render --mission-json` / `simulate` commands and by the mission experiment's figure.
# - rescueplan_experiment (experiment/): the paper's experiments (the `experiment` subcommand),
#   in-process on the core; no gRPC.
# - rescueplan_client_lib: the other subcommands, the backends (remote over gRPC; --local runs
#   rescueplan_api's RPC bodies) and the reports. No server target is linked anywhere here.
# main.cpp links the client and experiment libraries explicitly.
find_package(CLI11 CONFIG REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_package(yaml-cpp REQUIRED)

add_library(rescueplan_client_io STATIC
  io/cell_args.cpp
  io/manifest.cpp
  io/map_formats.cpp
  io/path_file.cpp
  io/pgm.cpp
  io/ros_yaml.cpp)
target_include_directories(rescueplan_client_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rescueplan_client_io PUBLIC rescueplan::core rescueplan::proto rescueplan::api
  PRIVATE yaml-cpp)

add_library(rescueplan_client_render STATIC
  render_mission.cpp)
target_include_directories(rescueplan_client_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rescueplan_client_render PUBLIC rescueplan::core)

add_library(rescueplan_experiment STATIC
  experiment/evaluation.cpp
  experiment/experiment_command.cpp
  experiment/markdown.cpp
  experiment/missions.cpp
  experiment/missions_report.cpp
  experiment/report.cpp
  experiment/scenarios.cpp
  experiment/suite.cpp
  experiment/tables.cpp)
target_include_directories(rescueplan_experiment PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rescueplan_experiment PUBLIC rescueplan_client_io
  rescueplan_client_render rescueplan::core CLI11::CLI11)

add_library(rescueplan_client_lib STATIC
  backend.cpp
  cli.cpp
  common.cpp
  evaluate_command.cpp
  health_command.cpp
  mission_backend.cpp
  mission_cli.cpp
  mission_commands.cpp
  plan_command.cpp
  plan_options.cpp
  render_command.cpp
  render_svg.cpp
  report.cpp
  scen_command.cpp
  table.cpp
  upload_command.cpp)
target_include_directories(rescueplan_client_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rescueplan_client_lib PUBLIC rescueplan::api rescueplan_client_io
  rescueplan_client_render rescueplan::core rescueplan::proto gRPC::grpc++ CLI11::CLI11)

add_executable(rescueplan main.cpp)
target_link_libraries(rescueplan PRIVATE rescueplan_client_lib rescueplan_experiment)
