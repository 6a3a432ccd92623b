# The core's tests, linked to the core only: core_tests (labels core), and the MovingAI .scen
# sweep apart as core_slow_tests (label slow; still run by CI). core_tsan_tests: the tests the
# ThreadSanitizer build runs (tests/CMakeLists.txt says which and why).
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
# step_cost_test tests a core-private header (the exact cost order, core/src/step_cost.h).
set(core_args LIBS rescueplan::core INCLUDES ${PROJECT_SOURCE_DIR}/core/src
  DEFINES RESCUEPLAN_TEST_DATA="${RESCUEPLAN_TEST_DATA}")
if(RESCUEPLAN_TSAN)
  list(TRANSFORM RESCUEPLAN_TSAN_CORE_TESTS APPEND .cpp OUTPUT_VARIABLE tsan_files)
  rescueplan_add_tests(core_tsan_tests FILES ${tsan_files} ${core_args} LABELS core TIMEOUT 300)
  return()
endif()
list(TRANSFORM RESCUEPLAN_CORE_TESTS APPEND .cpp OUTPUT_VARIABLE files)
rescueplan_add_tests(core_tests FILES ${files} ${core_args} LABELS core TIMEOUT 300)
rescueplan_add_tests(core_slow_tests FILES movingai_scen_slow_test.cpp ${core_args}
  LABELS slow TIMEOUT 1500)
