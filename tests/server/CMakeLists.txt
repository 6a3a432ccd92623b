# In-process service tests, linked to the server library (the very code rescueplan-server runs).
# Servers listen on 127.0.0.1:0 only. server_tsan_tests: the tests the ThreadSanitizer build runs
# (tests/CMakeLists.txt says which and why).
set(RESCUEPLAN_SERVER_TESTS
  auth_test
  bad_input_test
  concurrency_test
  health_reflection_test
  http_gateway_test
  memory_budget_test
  memory_limit_test
  mission_service_test
  plan_note_test
  redis_store_test
  replan_cache_test
  service_test
  session_codec_test
  store_concurrency_test
  store_contract_test
  units_test
  upload_test
  http_safety_test
  watch_test)
set(server_args LIBS rescueplan_server_lib)
if(RESCUEPLAN_TSAN)
  list(TRANSFORM RESCUEPLAN_TSAN_SERVER_TESTS APPEND .cpp OUTPUT_VARIABLE tsan_files)
  rescueplan_add_tests(server_tsan_tests FILES ${tsan_files} ${server_args}
    LABELS server TIMEOUT 600)
  return()
endif()
list(TRANSFORM RESCUEPLAN_SERVER_TESTS APPEND .cpp OUTPUT_VARIABLE files)
# plan_note_test reads the descriptor set proto/CMakeLists.txt writes (comments included).
rescueplan_add_tests(server_tests FILES ${files} ${server_args}
  DEFINES RESCUEPLAN_PROTOSET="${RESCUEPLAN_PROTOSET}"
  DEPENDS rescueplan_protoset
  LABELS server TIMEOUT 600)
