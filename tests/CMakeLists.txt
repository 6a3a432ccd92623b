find_package(GTest REQUIRED)
include(GoogleTest)
# Where the copied benchmark data lives (tests/data, see tests/data/README.md).
set(RESCUEPLAN_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)
foreach(sub core server client experiment e2e)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
