# libFuzzer targets (RESCUEPLAN_FUZZ=ON, Clang only; scripts/fuzz.sh builds and runs them).
# Every target is <name>_fuzz.cpp -> rescueplan_fuzz_<name>, with its seed corpus in
# corpus/<name>/. The whole project is compiled with -fsanitize=fuzzer-no-link,address,undefined
# (top-level CMakeLists.txt); only these executables link libFuzzer's main.

# --- What the targets link: the one place to update when code moves between libraries -------
# (the matching headers are named in fuzz_api.h). The client library holds the map and manifest
# readers (client/src/io); the API library the conversions and the upload assembler.
set(RESCUEPLAN_FUZZ_READERS_LIB rescueplan_client_io)
set(RESCUEPLAN_FUZZ_API_LIB rescueplan_api)
# fuzz_api.h includes both sides' headers, so every target links both.
set(RESCUEPLAN_FUZZ_LIBS rescueplan::core ${RESCUEPLAN_FUZZ_READERS_LIB} ${RESCUEPLAN_FUZZ_API_LIB})
set(RESCUEPLAN_FUZZ_TARGETS movingai_map movingai_scen ros_map manifest upload convert)

add_custom_target(rescueplan_fuzz)
foreach(name ${RESCUEPLAN_FUZZ_TARGETS})
  add_executable(rescueplan_fuzz_${name} ${name}_fuzz.cpp)
  target_include_directories(rescueplan_fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(rescueplan_fuzz_${name} PRIVATE ${RESCUEPLAN_FUZZ_LIBS})
  target_link_options(rescueplan_fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(rescueplan_fuzz rescueplan_fuzz_${name})
endforeach()

# Writes the binary seeds of the protobuf targets (scripts/fuzz.sh --make-seeds).
add_executable(rescueplan_fuzz_make_seeds make_seeds.cpp)
target_include_directories(rescueplan_fuzz_make_seeds PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rescueplan_fuzz_make_seeds PRIVATE ${RESCUEPLAN_FUZZ_LIBS})
