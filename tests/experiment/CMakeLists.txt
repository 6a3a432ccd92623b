# The experiment subcommand's scenario making, tables and suite, called in-process through
# rescueplan_experiment (no server, no gRPC). RESCUEPLAN_SOURCE_DIR lets the tests compare
# against the committed scenarios/ files.
rescueplan_add_tests(experiment_tests
  FILES missions_test.cpp scenarios_test.cpp suite_test.cpp tables_test.cpp
  LIBS rescueplan_experiment
  DEFINES RESCUEPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  LABELS experiment TIMEOUT 600)
