find_package(GTest REQUIRED)
include(GoogleTest)
# Where the copied benchmark data lives (tests/data, see tests/data/README.md).
set(RESCUEPLAN_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)
# Helpers shared by tests of several folders (tests/support/*.h), header-only.
include_directories(${CMAKE_CURRENT_SOURCE_DIR}/support)

# One GoogleTest executable per test folder (and kind), its files compiled in unity batches: the
# gtest, gRPC and protobuf headers and their inline code were compiled again for every one of 60
# test files, which was most of the build (docs/performance.md, "Tests and CI"). Every test file
# keeps its definitions in an anonymous namespace, so files of one batch cannot clash silently
# (a clash is a compile error). RESCUEPLAN_TEST_UNITY=OFF compiles one file at a time, e.g. to
# find which file a compile error belongs to.
option(RESCUEPLAN_TEST_UNITY "Compile each test executable's files in unity batches" ON)
# rescueplan_add_tests(NAME FILES f.cpp... LIBS lib... LABELS l TIMEOUT s
#                      [DEFINES D=v...] [INCLUDES dir...] [DEPENDS target...])
# adds the executable NAME from FILES and one CTest test per GoogleTest case in it.
function(rescueplan_add_tests name)
  cmake_parse_arguments(T "" "LABELS;TIMEOUT" "FILES;LIBS;DEFINES;INCLUDES;DEPENDS" ${ARGN})
  add_executable(${name} ${T_FILES})
  if(RESCUEPLAN_TEST_UNITY)
    set_target_properties(${name} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 6)
  endif()
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gmock GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${T_INCLUDES})
  if(T_DEFINES)
    target_compile_definitions(${name} PRIVATE ${T_DEFINES})
  endif()
  if(T_DEPENDS)
    add_dependencies(${name} ${T_DEPENDS})
  endif()
  gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST
    PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT})
endfunction()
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
