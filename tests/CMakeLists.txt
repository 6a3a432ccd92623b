find_package(GTest REQUIRED)
include(GoogleTest)
# Where the copied benchmark data lives (tests/data, see tests/data/README.md).
set(RESCUEPLAN_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)
# Helpers shared by tests of several folders (tests/support/*.h), header-only.
include_directories(${CMAKE_CURRENT_SOURCE_DIR}/support)
set(RESCUEPLAN_TEST_DIRS core)
if(RESCUEPLAN_BUILD_SERVICE)
  # These need the proto and API libraries, the server and the client.
  list(APPEND RESCUEPLAN_TEST_DIRS api server client experiment e2e browser load)
endif()
# The ThreadSanitizer build (RESCUEPLAN_TSAN) runs only the tests named here: those that start
# threads and whose every thread TSan can see. Tests that go through gRPC calls are left out:
# Debian's libgrpc is not instrumented, so TSan misses the synchronisation with which gRPC hands
# messages and call objects between its threads and reports each hand-off as a race in our code
# (docs/decisions.md, "Testing"). Update these lists when such a test is added.
set(RESCUEPLAN_TSAN_CORE_TESTS concurrent_plan_test)
set(RESCUEPLAN_TSAN_SERVER_TESTS memory_budget_test store_concurrency_test units_test)
if(RESCUEPLAN_TSAN)
  set(RESCUEPLAN_TEST_DIRS core server)
endif()
foreach(sub ${RESCUEPLAN_TEST_DIRS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
# `rescueplan_tsan_tests` builds just those tests (scripts/test.sh), not the programs.
if(RESCUEPLAN_TSAN)
  add_custom_target(rescueplan_tsan_tests)
  foreach(sub ${RESCUEPLAN_TEST_DIRS})
    get_property(targets DIRECTORY ${sub} PROPERTY BUILDSYSTEM_TARGETS)
    if(targets)
      add_dependencies(rescueplan_tsan_tests ${targets})
    endif()
  endforeach()
endif()
