# End-to-end tests against the real rescueplan-server binary (127.0.0.1:0, --port-file).
# - e2e_tests: C++ clients over TCP (server_e2e_test, the SQLite and Redis stores through the
#   binary, security).
# - e2e_reflection_client: a Node.js client that has never seen the .proto
#   (@grpc/grpc-js + grpc-js-reflection-client, `npm ci` by scripts/setup.sh or by the script)
#   runs the README's grpcurl request bodies. Skips (code 77) only when node or npm is missing,
#   and fails instead under CI=true (packages pinned by package-lock.json here).
if(TARGET rescueplan-server)
  find_package(gRPC CONFIG REQUIRED)
  # server_e2e_test checks answers against the core library; the store tests kill and restart
  # the binary (SQLite) and run two replicas behind a round-robin channel (Redis); the security
  # tests cover TLS, mutual TLS, tokens, tenants, the non-loopback refusal, no port sharing and
  # the client's --token / --tls-* (certificates made with the openssl command at test time).
  rescueplan_add_tests(e2e_tests
    FILES server_e2e_test.cpp sqlite_store_e2e_test.cpp redis_store_e2e_test.cpp
      security_e2e_test.cpp
    LIBS rescueplan::core rescueplan::proto gRPC::grpc++
    DEFINES
      RESCUEPLAN_SERVER_BIN="$<TARGET_FILE:rescueplan-server>"
      RESCUEPLAN_CLIENT_BIN="$<TARGET_FILE:rescueplan>"
      RESCUEPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    DEPENDS rescueplan-server rescueplan
    LABELS e2e TIMEOUT 600)

  add_test(NAME e2e_reflection_client
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/reflection_client.sh
      $<TARGET_FILE:rescueplan-server> ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/node)
  set_tests_properties(e2e_reflection_client PROPERTIES LABELS e2e TIMEOUT 900 SKIP_RETURN_CODE 77)
endif()
