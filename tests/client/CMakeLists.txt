# Client tests. Reader tests call rescueplan_client_io in-process; the CLI tests run the built
# `rescueplan` binary as a subprocess, against a real `rescueplan-server` started on 127.0.0.1:0
# (--port-file) and in --local mode, so both binaries are built first.
rescueplan_add_tests(client_tests
  FILES cli_output_test.cpp cli_test.cpp manifest_test.cpp map_formats_test.cpp
    mission_cli_test.cpp
    render_mission_test.cpp
  LIBS rescueplan_client_lib
  DEFINES
    RESCUEPLAN_TEST_DATA="${RESCUEPLAN_TEST_DATA}"
    RESCUEPLAN_CLIENT_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
    RESCUEPLAN_CLIENT_BINARY="$<TARGET_FILE:rescueplan>"
    RESCUEPLAN_SERVER_BINARY="$<TARGET_FILE:rescueplan-server>"
    RESCUEPLAN_PROJECT_VERSION="${PROJECT_VERSION}"
  DEPENDS rescueplan rescueplan-server
  LABELS client TIMEOUT 600)
