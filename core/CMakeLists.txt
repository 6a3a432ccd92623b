# rescueplan_core: the planner library. Pure C++20 and Eigen; no gRPC, protobuf or spdlog.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
file(GLOB RESCUEPLAN_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(rescueplan_core STATIC ${RESCUEPLAN_CORE_SOURCES})
add_library(rescueplan::core ALIAS rescueplan_core)
target_include_directories(rescueplan_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rescueplan_core PUBLIC Eigen3::Eigen)
target_compile_options(rescueplan_core PRIVATE $<$<CONFIG:Release>:-O3>)
