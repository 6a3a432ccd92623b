# One GoogleTest executable per file: the experiment subcommand's scenario making, tables and
# suite, called in-process through rescueplan_experiment (no server, no gRPC).
# RESCUEPLAN_SOURCE_DIR lets the tests compare against the committed scenarios/ files.
set(RESCUEPLAN_EXPERIMENT_TESTS
  missions_test
  scenarios_test
  suite_test
  tables_test)
foreach(name ${RESCUEPLAN_EXPERIMENT_TESTS})
  add_executable(experiment_${name} ${name}.cpp)
  target_link_libraries(experiment_${name} PRIVATE rescueplan_experiment GTest::gmock
    GTest::gtest_main)
  target_compile_definitions(experiment_${name} PRIVATE
    RESCUEPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(experiment_${name} DISCOVERY_MODE PRE_TEST
    PROPERTIES LABELS experiment TIMEOUT 600)
endforeach()
