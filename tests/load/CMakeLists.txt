# A bounded load test of the real rescueplan-server on 127.0.0.1 (label "load"): 64 concurrent
# clients for RESCUEPLAN_LOAD_SECONDS (default 30) seconds. Not a unit test: it checks the
# server's design (health never waits for workers) under load. It runs alone (RUN_SERIAL): its
# health bound is a latency, which other tests on the same 2 cores would distort.
if(TARGET rescueplan-server)
  find_package(gRPC CONFIG REQUIRED)
  add_executable(load_server_load_test server_load_test.cpp)
  target_include_directories(load_server_load_test PRIVATE
    ${PROJECT_SOURCE_DIR}/tests/e2e ${PROJECT_SOURCE_DIR}/tests/server)
  target_link_libraries(load_server_load_test PRIVATE rescueplan::core rescueplan::proto
    gRPC::grpc++ GTest::gmock GTest::gtest_main)
  target_compile_definitions(load_server_load_test PRIVATE
    RESCUEPLAN_SERVER_BIN="$<TARGET_FILE:rescueplan-server>")
  add_dependencies(load_server_load_test rescueplan-server)
  add_test(NAME load_server_load_test COMMAND load_server_load_test)
  set_tests_properties(load_server_load_test PROPERTIES LABELS load TIMEOUT 300 RUN_SERIAL TRUE)
endif()
