# In-process service tests: one GoogleTest executable per *_test.cpp, linked to the server
# library (the very code rescueplan-server runs). Servers listen on 127.0.0.1:0 only.
file(GLOB RESCUEPLAN_SERVER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(src ${RESCUEPLAN_SERVER_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(server_${name} ${src})
  target_include_directories(server_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(server_${name} PRIVATE rescueplan_server_lib GTest::gmock GTest::gtest_main)
  gtest_discover_tests(server_${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS server TIMEOUT 600)
endforeach()
# The descriptor set proto/CMakeLists.txt writes (comments included).
if(TARGET server_plan_note_test)
  add_dependencies(server_plan_note_test rescueplan_protoset)
  target_compile_definitions(server_plan_note_test PRIVATE RESCUEPLAN_PROTOSET="${RESCUEPLAN_PROTOSET}")
endif()
