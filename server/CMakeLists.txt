# rescueplan-server: the gRPC planning service. Everything but main.cpp goes into
# rescueplan_server_lib so the in-process tests (tests/server) run the very same service.
find_package(gRPC CONFIG REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Threads REQUIRED)

add_library(rescueplan_server_lib STATIC
  config.cpp
  planner_service.cpp
  proto_convert.cpp
  server.cpp
  session_store.cpp
  upload_assembler.cpp
  worker_pool.cpp)
target_include_directories(rescueplan_server_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rescueplan_server_lib PUBLIC
  rescueplan::core rescueplan::proto gRPC::grpc++ gRPC::grpc++_reflection
  spdlog::spdlog CLI11::CLI11 Threads::Threads)

add_executable(rescueplan-server main.cpp)
target_link_libraries(rescueplan-server PRIVATE rescueplan_server_lib)
