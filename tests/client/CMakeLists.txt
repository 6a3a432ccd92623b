# Client tests: one GoogleTest executable per file. Reader tests call rescueplan_client_io
# in-process; the CLI tests run the built `rescueplan` binary as a subprocess, against a real
# `rescueplan-server` started on 127.0.0.1:0 (--port-file) and in --local mode.
set(RESCUEPLAN_CLIENT_TESTS
  cli_output_test
  cli_test
  manifest_test
  map_formats_test
  mission_cli_test
  render_mission_test)
foreach(name ${RESCUEPLAN_CLIENT_TESTS})
  add_executable(client_${name} ${name}.cpp)
  target_link_libraries(client_${name} PRIVATE rescueplan_client_lib GTest::gmock GTest::gtest_main)
  target_compile_definitions(client_${name} PRIVATE
    RESCUEPLAN_TEST_DATA="${RESCUEPLAN_TEST_DATA}"
    RESCUEPLAN_CLIENT_TEST_DATA="${CMAKE_CURRENT_SOURCE_DIR}/data"
    RESCUEPLAN_CLIENT_BINARY="$<TARGET_FILE:rescueplan>"
    RESCUEPLAN_SERVER_BINARY="$<TARGET_FILE:rescueplan-server>"
    RESCUEPLAN_PROJECT_VERSION="${PROJECT_VERSION}")
  # The CLI tests run these binaries, so build them first.
  add_dependencies(client_${name} rescueplan rescueplan-server)
  if(name MATCHES "_slow_test$")
    gtest_discover_tests(client_${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS "client;slow" TIMEOUT 1500)
  else()
    gtest_discover_tests(client_${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS client TIMEOUT 600)
  endif()
endforeach()
