# One Google Benchmark program per benchmark file. Not built under sanitizers. Optimisation comes
# from the build type (measure with a Release build).
find_package(benchmark REQUIRED)
foreach(name astar_bench exact_bench fused_bench hypotheses_bench search_probe)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE rescueplan::core benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE RESCUEPLAN_TEST_DATA="${RESCUEPLAN_TEST_DATA_DIR}")
endforeach()
