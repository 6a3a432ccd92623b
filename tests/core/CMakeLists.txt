# One GoogleTest executable per *_test.cpp file in this folder, each linked to the core only.
# Files named *_slow_test.cpp get the CTest label "slow" (still run by CI).
file(GLOB RESCUEPLAN_CORE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(src ${RESCUEPLAN_CORE_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(core_${name} ${src})
  target_link_libraries(core_${name} PRIVATE rescueplan::core GTest::gtest_main)
  target_compile_definitions(core_${name} PRIVATE RESCUEPLAN_TEST_DATA="${RESCUEPLAN_TEST_DATA}")
  if(name MATCHES "_slow_test$")
    gtest_discover_tests(core_${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS slow TIMEOUT 1500)
  else()
    gtest_discover_tests(core_${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS core TIMEOUT 300)
  endif()
endforeach()
