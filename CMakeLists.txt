cmake_minimum_required(VERSION 3.25)
project(rescueplan VERSION 0.1.0 LANGUAGES CXX)

# One library per folder: core (pure C++), proto (generated once), api (messages <-> core, the RPC
# bodies), server, client. Dependencies point one way: core <- api <- server / client.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(RESCUEPLAN_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RESCUEPLAN_BUILD_TESTS "Build the GoogleTest suite" ON)
option(RESCUEPLAN_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(RESCUEPLAN_BUILD_SERVICE "Build proto, server and client (needs gRPC and Protobuf)" ON)
option(RESCUEPLAN_FUZZ "Build the libFuzzer targets of tests/fuzz (Clang only; ASan + UBSan)" OFF)
option(RESCUEPLAN_TSAN "Build everything with ThreadSanitizer (for the concurrency tests)" OFF)

option(RESCUEPLAN_WERROR "Treat warnings as errors (scripts/test.sh turns it on)" OFF)
add_compile_options(-Wall -Wextra -Wpedantic -Wshadow)
if(RESCUEPLAN_WERROR)
  add_compile_options(-Werror)
endif()
# GCC 12 at -O2/-O3 reports false -Wrestrict overlaps inside std::string's operator+, and a false
# -Wstringop-overread bound inside std::vector<unsigned char>'s operator<=> (known compiler bugs
# fixed in GCC 13); the noise would hide real warnings and break -Werror. With the sanitizers at
# -O1 it also reports std::function members of <regex>'s automaton states as maybe
# uninitialized: that warning stays on, but does not fail the build with GCC 12.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict -Wno-stringop-overread -Wno-error=maybe-uninitialized)
endif()
if(RESCUEPLAN_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(RESCUEPLAN_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "RESCUEPLAN_FUZZ needs Clang (libFuzzer): configure with CXX=clang++-14")
  endif()
  if(RESCUEPLAN_SANITIZE OR RESCUEPLAN_TSAN)
    message(FATAL_ERROR "RESCUEPLAN_FUZZ brings its own sanitizers: turn RESCUEPLAN_SANITIZE/TSAN off")
  endif()
  # Every library gets coverage feedback and the sanitizers; only the fuzz executables link
  # libFuzzer's main (-fsanitize=fuzzer, added in tests/fuzz).
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
    -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(RESCUEPLAN_TSAN)
  if(RESCUEPLAN_SANITIZE)
    message(FATAL_ERROR "ThreadSanitizer cannot be combined with AddressSanitizer")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

set(RESCUEPLAN_TEST_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/tests/data)
add_subdirectory(core)
if(RESCUEPLAN_BUILD_SERVICE)
  add_subdirectory(proto)
  add_subdirectory(api)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/server/CMakeLists.txt)
    add_subdirectory(server)
  endif()
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/client/CMakeLists.txt)
    add_subdirectory(client)
  endif()
  # The service and client libraries compile in unity batches: each of their files pulls in the
  # gRPC, protobuf and CLI11 headers, whose inline code was compiled again for every file (the
  # two builds were 23 of CI's 39 minutes). The core stays one file per object, so its
  # benchmarks measure the code as written.
  option(RESCUEPLAN_UNITY_BUILD "Compile the service and client libraries in unity batches" ON)
  if(RESCUEPLAN_UNITY_BUILD)
    foreach(target rescueplan_api rescueplan_server_lib rescueplan_client_io rescueplan_client_lib
                   rescueplan_experiment)
      if(TARGET ${target})
        set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
      endif()
    endforeach()
  endif()
endif()

if(RESCUEPLAN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(RESCUEPLAN_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(RESCUEPLAN_BUILD_BENCH AND NOT RESCUEPLAN_SANITIZE AND NOT RESCUEPLAN_FUZZ AND NOT RESCUEPLAN_TSAN AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
