find_package(GTest REQUIRED)
include(GoogleTest)
# Where the copied benchmark data lives (tests/data, see tests/data/README.md).
set(RESCUEPLAN_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(RESCUEPLAN_TEST_DIRS core)
if(RESCUEPLAN_BUILD_SERVICE)
  # These need the proto and API libraries, the server and the client.
  list(APPEND RESCUEPLAN_TEST_DIRS api server client experiment e2e load)
endif()
foreach(sub ${RESCUEPLAN_TEST_DIRS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
