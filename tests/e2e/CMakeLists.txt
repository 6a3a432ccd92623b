# End-to-end tests against the real rescueplan-server binary (127.0.0.1:0, --port-file).
# - e2e_server_e2e_test: C++ client over TCP, answers checked against the core library.
# - e2e_sqlite_store_e2e_test / e2e_redis_store_e2e_test: --store sqlite: and redis:// under
#   kill -9, restarts and two replicas behind a round-robin channel.
# - e2e_reflection_client: a Node.js client that has never seen the .proto
#   (@grpc/grpc-js + grpc-js-reflection-client, `npm ci` by scripts/setup.sh or by the script)
#   runs the README's grpcurl request bodies. Skips (code 77) only when node or npm is missing,
#   and fails instead under CI=true (packages pinned by package-lock.json here).
if(TARGET rescueplan-server)
  find_package(gRPC CONFIG REQUIRED)
  add_executable(e2e_server_e2e_test server_e2e_test.cpp)
  target_include_directories(e2e_server_e2e_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(e2e_server_e2e_test PRIVATE rescueplan::core rescueplan::proto
    gRPC::grpc++ GTest::gmock GTest::gtest_main)
  target_compile_definitions(e2e_server_e2e_test PRIVATE
    RESCUEPLAN_SERVER_BIN="$<TARGET_FILE:rescueplan-server>"
    RESCUEPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(e2e_server_e2e_test rescueplan-server)
  gtest_discover_tests(e2e_server_e2e_test DISCOVERY_MODE PRE_TEST PROPERTIES LABELS e2e TIMEOUT 600)

  # The durable stores through the real binary: SQLite killed and restarted, Redis replicas.
  foreach(name sqlite_store_e2e_test redis_store_e2e_test)
    add_executable(e2e_${name} ${name}.cpp)
    target_include_directories(e2e_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
      ${PROJECT_SOURCE_DIR}/tests/support)
    target_link_libraries(e2e_${name} PRIVATE rescueplan::proto gRPC::grpc++ GTest::gmock
      GTest::gtest_main)
    target_compile_definitions(e2e_${name} PRIVATE
      RESCUEPLAN_SERVER_BIN="$<TARGET_FILE:rescueplan-server>")
    add_dependencies(e2e_${name} rescueplan-server)
    gtest_discover_tests(e2e_${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS e2e TIMEOUT 300)
  endforeach()
  # TLS, mutual TLS, tokens, tenants, the non-loopback refusal, no port sharing, the client's
  # --token / --tls-* (certificates made with the openssl command at test time).
  add_executable(e2e_security_e2e_test security_e2e_test.cpp)
  target_include_directories(e2e_security_e2e_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(e2e_security_e2e_test PRIVATE rescueplan::proto gRPC::grpc++
    GTest::gmock GTest::gtest_main)
  target_compile_definitions(e2e_security_e2e_test PRIVATE
    RESCUEPLAN_SERVER_BIN="$<TARGET_FILE:rescueplan-server>"
    RESCUEPLAN_CLIENT_BIN="$<TARGET_FILE:rescueplan>")
  add_dependencies(e2e_security_e2e_test rescueplan-server rescueplan)
  gtest_discover_tests(e2e_security_e2e_test DISCOVERY_MODE PRE_TEST PROPERTIES LABELS e2e TIMEOUT 600)

  add_test(NAME e2e_reflection_client
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/reflection_client.sh
      $<TARGET_FILE:rescueplan-server> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/node)
  set_tests_properties(e2e_reflection_client PROPERTIES LABELS e2e TIMEOUT 900 SKIP_RETURN_CODE 77)
endif()
