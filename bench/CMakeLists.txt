# One Google Benchmark program per benchmark file. Not built under sanitizers. Optimisation comes
# from the build type (measure with a Release build).
find_package(benchmark REQUIRED)
foreach(name astar_bench exact_bench fused_bench hypotheses_bench search_probe)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE rescueplan::core benchmark::benchmark)
  target_compile_definitions(${name} PRIVATE RESCUEPLAN_TEST_DATA="${RESCUEPLAN_TEST_DATA_DIR}")
endforeach()
# The exact strategy's constructed worst case is the one its tests use (header-only).
target_include_directories(exact_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)

# Service benchmarks (not tests; figures in docs/performance.md), linked to the server library:
# - rescueplan-service-bench: the whole service on loopback;
# - rescueplan-store-bench: what each session store costs per upload and per Plan, and
#   throughput with one or two replicas (usage at the top of store_bench.cpp);
# - rescueplan-mission-bench: Observe + replan and Plan with a warm cache, in-process.
if(TARGET rescueplan_server_lib)
  foreach(name service store mission)
    add_executable(rescueplan-${name}-bench ${name}_bench.cpp)
    target_link_libraries(rescueplan-${name}-bench PRIVATE rescueplan_server_lib)
  endforeach()
endif()
