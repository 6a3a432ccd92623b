# One GoogleTest executable per test file listed here, each linked to the core only.
# Files named *_slow_test get the CTest label "slow" (still run by CI).
set(RESCUEPLAN_CORE_TESTS
  allocator_test
  astar_property_test
  astar_test
  belief_test
  cell_text_test
  concurrent_plan_test
  evaluate_test
  exact_test
  fused_astar_reference_test
  fused_astar_test
  goal_fields_test
  grid_test
  hypotheses_test
  map_set_test
  metrics_test
  mission_test
  movingai_scen_slow_test
  movingai_test
  options_test
  posterior_test
  repair_test
  rng_test
  status_test
  step_cost_test
  strategies_property_test
  strategies_test
)
foreach(name ${RESCUEPLAN_CORE_TESTS})
  if(RESCUEPLAN_TSAN AND NOT name IN_LIST RESCUEPLAN_TSAN_CORE_TESTS)
    continue()
  endif()
  add_executable(core_${name} ${name}.cpp)
  target_link_libraries(core_${name} PRIVATE rescueplan::core GTest::gtest_main)
  target_compile_definitions(core_${name} PRIVATE RESCUEPLAN_TEST_DATA="${RESCUEPLAN_TEST_DATA}")
  if(name STREQUAL "step_cost_test")
    # Tests a core-private header (the exact cost order, core/src/step_cost.h).
    target_include_directories(core_${name} PRIVATE ${PROJECT_SOURCE_DIR}/core/src)
  endif()
  if(name MATCHES "_slow_test$")
    gtest_discover_tests(core_${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS slow TIMEOUT 1500)
  else()
    gtest_discover_tests(core_${name} DISCOVERY_MODE PRE_TEST PROPERTIES LABELS core TIMEOUT 300)
  endif()
endforeach()
