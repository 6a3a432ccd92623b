# In-process service tests: one GoogleTest executable per file, linked to the server library
# (the very code rescueplan-server runs). Servers listen on 127.0.0.1:0 only.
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
foreach(name ${RESCUEPLAN_SERVER_TESTS})
  if(RESCUEPLAN_TSAN AND NOT name IN_LIST RESCUEPLAN_TSAN_SERVER_TESTS)
    continue()
  endif()
  add_executable(server_${name} ${name}.cpp)
  target_include_directories(server_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}
    ${PROJECT_SOURCE_DIR}/tests/support)
  target_link_libraries(server_${name} PRIVATE rescueplan_server_lib GTest::gmock GTest::gtest_main)
  gtest_discover_tests(server_${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS server TIMEOUT 600)
endforeach()
# The descriptor set proto/CMakeLists.txt writes (comments included).
if(TARGET server_plan_note_test)
  add_dependencies(server_plan_note_test rescueplan_protoset)
  target_compile_definitions(server_plan_note_test PRIVATE RESCUEPLAN_PROTOSET="${RESCUEPLAN_PROTOSET}")
endif()
