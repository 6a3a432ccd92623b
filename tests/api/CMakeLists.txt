# rescueplan_api tests: one GoogleTest executable per file, linked to the API library only (no
# server, no client): conversions, the status mapping, the RPC bodies, upload assembly.
set(RESCUEPLAN_API_TESTS
  convert_test
  handlers_test
  json_test)
foreach(name ${RESCUEPLAN_API_TESTS})
  add_executable(api_${name} ${name}.cpp)
  target_link_libraries(api_${name} PRIVATE rescueplan::api GTest::gmock GTest::gtest_main)
  gtest_discover_tests(api_${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS api TIMEOUT 300)
endforeach()
