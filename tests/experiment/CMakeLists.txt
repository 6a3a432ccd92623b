# One GoogleTest executable per *_test.cpp: the experiment subcommand's scenario making, tables
# and suite, called in-process through rescueplan_client_lib (no server needed).
# RESCUEPLAN_SOURCE_DIR lets the tests compare against the committed scenarios/ files.
file(GLOB RESCUEPLAN_EXPERIMENT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(src ${RESCUEPLAN_EXPERIMENT_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(experiment_${name} ${src})
  target_link_libraries(experiment_${name} PRIVATE rescueplan_client_lib GTest::gtest_main)
  target_compile_definitions(experiment_${name} PRIVATE
    RESCUEPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(experiment_${name} DISCOVERY_MODE PRE_TEST
    PROPERTIES LABELS experiment TIMEOUT 600)
endforeach()
