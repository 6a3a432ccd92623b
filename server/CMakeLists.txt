# rescueplan-server: the gRPC planning service. Everything but main.cpp goes into
# rescueplan_server_lib so the in-process tests (tests/server) run the very same service. The RPC
# bodies and conversions are rescueplan_api's (proto/api); this folder holds the transport:
# reactors, the session stores (memory, SQLite, Redis), the worker pool, flags, health and
# reflection.
find_package(gRPC CONFIG REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Threads REQUIRED)
find_package(Protobuf REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
pkg_check_modules(HIREDIS REQUIRED IMPORTED_TARGET hiredis)

add_library(rescueplan_server_lib STATIC
  auth.cpp
  config.cpp
  memory_budget.cpp
  memory_session_store.cpp
  planner_service.cpp
  planner_service_mission.cpp
  redis_session_store.cpp
  replan_cache.cpp
  server.cpp
  session_codec.cpp
  session_events.cpp
  sqlite_session_store.cpp
  store_common.cpp
  store_factory.cpp
  tls.cpp
  upload_reactor.cpp
  worker_pool.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/grpc/health/v1/health.proto)
# Only the descriptor of grpc.health.v1 is needed (for reflection; see health.proto).
set(RESCUEPLAN_SERVER_GEN ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${RESCUEPLAN_SERVER_GEN})
protobuf_generate(TARGET rescueplan_server_lib LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR} PROTOC_OUT_DIR ${RESCUEPLAN_SERVER_GEN})
target_include_directories(rescueplan_server_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
  PRIVATE ${RESCUEPLAN_SERVER_GEN})
target_link_libraries(rescueplan_server_lib PUBLIC
  rescueplan::api rescueplan::core rescueplan::proto gRPC::grpc++ gRPC::grpc++_reflection
  spdlog::spdlog CLI11::CLI11 Threads::Threads OpenSSL::Crypto OpenSSL::SSL
  PRIVATE PkgConfig::SQLITE3 PkgConfig::HIREDIS)

# --- HTTP gateway and browser console (issue 14) ---------------------------------------------
# cpp-httplib from Debian, through pkg-config so its build's defines (OpenSSL, zlib, brotli
# support) match the library's.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# The console's files become byte arrays in console_assets.cpp (rebuilt when any file changes).
file(GLOB RESCUEPLAN_CONSOLE_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/console/*)
add_custom_command(OUTPUT ${RESCUEPLAN_SERVER_GEN}/console_assets.cpp
  COMMAND ${CMAKE_COMMAND} -DDIR=${CMAKE_CURRENT_SOURCE_DIR}/console
    -DOUT=${RESCUEPLAN_SERVER_GEN}/console_assets.cpp -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_console.cmake
  DEPENDS ${RESCUEPLAN_CONSOLE_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_console.cmake
  COMMENT "Embedding the browser console")
target_sources(rescueplan_server_lib PRIVATE http_api.cpp http_events.cpp http_gateway.cpp
  ${RESCUEPLAN_SERVER_GEN}/console_assets.cpp)
target_link_libraries(rescueplan_server_lib PUBLIC PkgConfig::CPP_HTTPLIB)
# ----------------------------------------------------------------------------------------------

add_executable(rescueplan-server main.cpp)
target_link_libraries(rescueplan-server PRIVATE rescueplan_server_lib)

# A small loopback benchmark of the whole service (not a test; figures in docs/performance.md).
add_executable(rescueplan-service-bench service_bench.cpp)
target_link_libraries(rescueplan-service-bench PRIVATE rescueplan_server_lib)

# What each session store costs per upload and per Plan, and throughput with one or two replicas
# (not a test; usage at the top of store_bench.cpp; figures in docs/performance.md).
add_executable(rescueplan-store-bench store_bench.cpp)
target_link_libraries(rescueplan-store-bench PRIVATE rescueplan_server_lib)

# The issue 11 replanning targets in-process (Observe + replan and Plan with a warm cache).
add_executable(rescueplan-mission-bench mission_bench.cpp)
target_link_libraries(rescueplan-mission-bench PRIVATE rescueplan_server_lib)
